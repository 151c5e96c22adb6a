#include <splitprint/printer/gcode_line.hpp>

#include <gtest/gtest.h>

namespace sp = splitprint::printer;

TEST(StripGcodeLine, RemovesCommentsAndCollapsesBlanks) {
  EXPECT_EQ(sp::strip_gcode_line("G1  X10\tY20 ; move"), "G1 X10 Y20");
  EXPECT_EQ(sp::strip_gcode_line("  G1 (inline) X1 (unclosed"), "G1 X1");
  EXPECT_EQ(sp::strip_gcode_line("G28\r\n"), "G28");
  EXPECT_EQ(sp::strip_gcode_line("; only a comment"), "");
  EXPECT_EQ(sp::strip_gcode_line("   \t "), "");
  EXPECT_EQ(sp::strip_gcode_line("(all comment)"), "");
}

TEST(StripGcodeLine, KeepsTextOfTextCommands) {
  EXPECT_EQ(sp::strip_gcode_line("M117 Layer  (1 of 3) ; c"), "M117 Layer  (1 of 3)");
  EXPECT_EQ(sp::strip_gcode_line("M23 part.gco"), "M23 part.gco");
  EXPECT_EQ(sp::strip_gcode_line("M117"), "M117");
}

TEST(Checksum, IsXorOfBytes) {
  EXPECT_EQ(sp::gcode_checksum(""), 0);
  EXPECT_EQ(sp::gcode_checksum("N0 M110 N0"), 'N' ^ '0' ^ ' ' ^ 'M' ^ '1' ^ '1' ^ '0' ^ ' ' ^ 'N' ^ '0');
  // The classic Marlin documentation example.
  EXPECT_EQ(sp::format_numbered_line(123, "M104 S200"), "N123 M104 S200*" + std::to_string(sp::gcode_checksum("N123 M104 S200")));
}

TEST(NumberedLine, RoundTrips) {
  const auto line = sp::format_numbered_line(4711, "G1 X1.5 Y-2 E0.03");
  const auto parsed = sp::parse_numbered_line(line);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(parsed->number, 4711);
  EXPECT_EQ(parsed->command, "G1 X1.5 Y-2 E0.03");
  EXPECT_TRUE(parsed->checksum_matches);
}

TEST(NumberedLine, DetectsCorruption) {
  auto line = sp::format_numbered_line(7, "G1 X10");
  line[5] = '9';  // X10 -> X90, checksum now wrong
  const auto parsed = sp::parse_numbered_line(line);
  ASSERT_TRUE(parsed.ok());
  ASSERT_TRUE(parsed->checksum.has_value());
  EXPECT_FALSE(parsed->checksum_matches);
}

TEST(NumberedLine, PlainAndMalformedLines) {
  const auto plain = sp::parse_numbered_line("M105");
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->number.has_value());
  EXPECT_FALSE(plain->checksum.has_value());
  EXPECT_EQ(plain->command, "M105");

  const auto bad_sum = sp::parse_numbered_line("N1 G28*abc");
  ASSERT_FALSE(bad_sum.ok());
  EXPECT_EQ(bad_sum.error().code, sp::Errc::malformed_gcode);
  EXPECT_NE(bad_sum.error().message.find("\"N1 G28*abc\""), std::string::npos);

  EXPECT_FALSE(sp::parse_numbered_line("N1 G28*300").ok());
  EXPECT_FALSE(sp::parse_numbered_line("Nx G28*3").ok());
}

TEST(GcodeCommand, ParsesCodeAndWords) {
  const auto move = sp::parse_gcode_command("G1 X10.5 Y-3 E.25 F3000");
  ASSERT_TRUE(move.ok()) << move.error().message;
  EXPECT_EQ(move->code(), "G1");
  EXPECT_TRUE(move->is('G', 1));
  EXPECT_DOUBLE_EQ(*move->value('X'), 10.5);
  EXPECT_DOUBLE_EQ(*move->value('Y'), -3.0);
  EXPECT_DOUBLE_EQ(*move->value('E'), 0.25);
  EXPECT_DOUBLE_EQ(*move->value('f'), 3000.0);
  EXPECT_FALSE(move->has('Z'));

  const auto home = sp::parse_gcode_command("G28 X Y");
  ASSERT_TRUE(home.ok());
  EXPECT_TRUE(home->has('X'));
  EXPECT_FALSE(home->value('X').has_value());

  const auto tool = sp::parse_gcode_command("T1");
  ASSERT_TRUE(tool.ok());
  EXPECT_EQ(tool->code(), "T1");

  const auto packed = sp::parse_gcode_command("g1x1y2");
  ASSERT_TRUE(packed.ok());
  EXPECT_EQ(packed->code(), "G1");
  EXPECT_EQ(packed->words.size(), 2u);

  const auto sub = sp::parse_gcode_command("G29.1 Z0.2");
  ASSERT_TRUE(sub.ok());
  EXPECT_EQ(sub->code(), "G29.1");
  EXPECT_EQ(sub->subcode, 1);
}

TEST(GcodeCommand, TextArgument) {
  const auto msg = sp::parse_gcode_command("M117 Printing X1 part");
  ASSERT_TRUE(msg.ok());
  EXPECT_EQ(msg->text, "Printing X1 part");
  EXPECT_TRUE(msg->words.empty());
}

TEST(GcodeCommand, ErrorsQuoteTheLine) {
  for (const char* bad : {"", "X10", "G", "G1 X1.2.3", "G1 X--1", "G1 #", "@pause"}) {
    const auto parsed = sp::parse_gcode_command(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_EQ(parsed.error().code, sp::Errc::malformed_gcode);
    EXPECT_NE(parsed.error().message.find("\"" + std::string(bad) + "\""), std::string::npos)
        << parsed.error().message;
  }
}
