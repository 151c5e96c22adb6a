#include <splitprint/printer/response.hpp>

#include <gtest/gtest.h>

namespace sp = splitprint::printer;
using sp::ResponseKind;

TEST(ResponseParser, PlainAndAdvancedOk) {
  const auto plain = sp::parse_response("ok\r\n");
  EXPECT_EQ(plain.kind, ResponseKind::ok);
  EXPECT_FALSE(plain.is_advanced_ok());

  const auto advanced = sp::parse_response("ok N4711 P15 B3");
  EXPECT_EQ(advanced.kind, ResponseKind::ok);
  EXPECT_TRUE(advanced.is_advanced_ok());
  EXPECT_EQ(advanced.line, 4711);
  EXPECT_EQ(advanced.planner_free, 15);
  EXPECT_EQ(advanced.buffer_free, 3);
}

TEST(ResponseParser, OkWithTemperatureReport) {
  const auto r = sp::parse_response("ok T:210.3 /210.0 B:59.8 /60.0 @:127 B@:64");
  EXPECT_EQ(r.kind, ResponseKind::ok);
  EXPECT_FALSE(r.is_advanced_ok());  // B:59.8 is the bed, not ADVANCED_OK's B
  ASSERT_NE(r.temperature("T"), nullptr);
  EXPECT_DOUBLE_EQ(r.temperature("T")->current, 210.3);
  EXPECT_DOUBLE_EQ(*r.temperature("T")->target, 210.0);
  ASSERT_NE(r.temperature("B"), nullptr);
  EXPECT_DOUBLE_EQ(r.temperature("B")->current, 59.8);
  EXPECT_EQ(r.temperatures.size(), 2u);  // @ and B@ are heater powers
}

TEST(ResponseParser, AutoreportAndHeatingReports) {
  const auto autoreport = sp::parse_response(" T:25.00 /0.00 B:24.50 /0.00 T0:25.00 /0.00 @:0 B@:0");
  EXPECT_EQ(autoreport.kind, ResponseKind::temperature);
  EXPECT_EQ(autoreport.temperatures.size(), 3u);
  EXPECT_NE(autoreport.temperature("T0"), nullptr);

  const auto heating = sp::parse_response("T:150.2 /210.0 B:60.0 /60.0 @:127 B@:0 W:?");
  EXPECT_EQ(heating.kind, ResponseKind::temperature);
  EXPECT_DOUBLE_EQ(heating.temperature("T")->current, 150.2);

  const auto packed = sp::parse_response("T:20.5/0.0 B:21/0");
  EXPECT_EQ(packed.kind, ResponseKind::temperature);
  EXPECT_DOUBLE_EQ(*packed.temperature("T")->target, 0.0);
  EXPECT_DOUBLE_EQ(packed.temperature("B")->current, 21.0);
}

TEST(ResponseParser, ResendRequests) {
  const auto marlin = sp::parse_response("Resend: 42");
  EXPECT_EQ(marlin.kind, ResponseKind::resend);
  EXPECT_EQ(marlin.line, 42);
  EXPECT_EQ(sp::parse_response("Resend:7").line, 7);
  const auto rs = sp::parse_response("rs N13");
  EXPECT_EQ(rs.kind, ResponseKind::resend);
  EXPECT_EQ(rs.line, 13);
  EXPECT_EQ(sp::parse_response("rs 14").line, 14);
  EXPECT_EQ(sp::parse_response("Resend: soon").kind, ResponseKind::other);
}

TEST(ResponseParser, ProtocolErrors) {
  const auto checksum = sp::parse_response("Error:checksum mismatch, Last Line: 41");
  EXPECT_EQ(checksum.kind, ResponseKind::error);
  EXPECT_EQ(checksum.error, sp::ErrorKind::checksum_mismatch);
  EXPECT_EQ(checksum.line, 41);

  const auto number = sp::parse_response("Error:Line Number is not Last Line Number+1, Last Line: 99");
  EXPECT_EQ(number.error, sp::ErrorKind::line_number);
  EXPECT_EQ(number.line, 99);

  EXPECT_EQ(sp::parse_response("Error:No Checksum with line number, Last Line: 3").error, sp::ErrorKind::missing_checksum);
  EXPECT_EQ(sp::parse_response("Error:No Line Number with checksum, Last Line: 3").error,
            sp::ErrorKind::missing_line_number);
  const auto other = sp::parse_response("Error:Something odd");
  EXPECT_EQ(other.kind, ResponseKind::error);
  EXPECT_EQ(other.error, sp::ErrorKind::other);
  EXPECT_FALSE(other.line.has_value());
}

TEST(ResponseParser, Halts) {
  EXPECT_EQ(sp::parse_response("Error:Printer halted. kill() called!").kind, ResponseKind::halted);
  EXPECT_EQ(sp::parse_response("Error:Printer halted").kind, ResponseKind::halted);
  EXPECT_EQ(sp::parse_response("Error:Thermal Runaway, system stopped! Heater_ID: 0").kind, ResponseKind::halted);
  EXPECT_EQ(sp::parse_response("Error:MINTEMP triggered, system stopped! Heater_ID: bed").kind, ResponseKind::halted);
  const auto halted = sp::parse_response("Error:Printer halted");
  EXPECT_EQ(halted.text, "Printer halted");
}

TEST(ResponseParser, BusyWaitStart) {
  EXPECT_EQ(sp::parse_response("echo:busy: processing").kind, ResponseKind::busy);
  EXPECT_EQ(sp::parse_response("busy: processing").kind, ResponseKind::busy);
  EXPECT_EQ(sp::parse_response("echo:busy: paused for user").kind, ResponseKind::paused_for_user);
  EXPECT_EQ(sp::parse_response("busy: paused for input").kind, ResponseKind::paused_for_user);
  EXPECT_EQ(sp::parse_response("wait").kind, ResponseKind::wait);
  EXPECT_EQ(sp::parse_response("start").kind, ResponseKind::start);
  EXPECT_EQ(sp::parse_response("started").kind, ResponseKind::other);
  const auto echo = sp::parse_response("echo:Unknown command: \"X1\"");
  EXPECT_EQ(echo.kind, ResponseKind::echo);
  EXPECT_EQ(echo.text, "Unknown command: \"X1\"");
}

TEST(ResponseParser, CapabilitiesAndFirmware) {
  const auto on = sp::parse_response("Cap:AUTOREPORT_TEMP:1");
  EXPECT_EQ(on.kind, ResponseKind::capability);
  EXPECT_EQ(on.text, "AUTOREPORT_TEMP");
  EXPECT_TRUE(on.capability_enabled);
  const auto off = sp::parse_response("Cap:EMERGENCY_PARSER:0");
  EXPECT_EQ(off.text, "EMERGENCY_PARSER");
  EXPECT_FALSE(off.capability_enabled);
  const auto name = sp::parse_response("FIRMWARE_NAME:Marlin 2.1.2 (Sim) SOURCE_CODE_URL:github.com/MarlinFirmware/Marlin");
  EXPECT_EQ(name.kind, ResponseKind::firmware_info);
}

TEST(ResponseParser, HostActions) {
  for (const char* action : {"pause", "resume", "cancel"}) {
    const auto r = sp::parse_response(std::string("//action:") + action);
    EXPECT_EQ(r.kind, ResponseKind::action);
    EXPECT_EQ(r.text, action);
  }
  EXPECT_EQ(sp::parse_response("// action:notification Heating").text, "notification Heating");
}

TEST(ResponseParser, PositionReport) {
  const auto r = sp::parse_response("X:10.00 Y:20.50 Z:0.30 E:1.25 Count X:800 Y:1640 Z:120");
  ASSERT_EQ(r.kind, ResponseKind::position);
  EXPECT_DOUBLE_EQ(r.position->x, 10.0);
  EXPECT_DOUBLE_EQ(r.position->y, 20.5);
  EXPECT_DOUBLE_EQ(r.position->z, 0.3);
  EXPECT_DOUBLE_EQ(r.position->e, 1.25);
}

TEST(ResponseParser, GarbageIsOtherNeverACrash) {
  for (const char* junk : {"", "   ", "\x01\x02\xff", "T:", "T:abc /", "ok N P B", "okay", "Resend:", "X:1",
                           "T:1 /", "B:-.", "ok T:-", "Error:", "Cap:", "//action:", "ok N99999999999999999999999"}) {
    const auto r = sp::parse_response(junk);
    (void)r;
  }
  EXPECT_EQ(sp::parse_response("okay").kind, ResponseKind::other);
  EXPECT_EQ(sp::parse_response("Resend:").kind, ResponseKind::other);
  EXPECT_EQ(sp::parse_response("ok N99999999999999999999999").kind, ResponseKind::ok);
  EXPECT_FALSE(sp::parse_response("ok N99999999999999999999999").line.has_value());
}
