#include <splitprint/printer/errors.hpp>

namespace splitprint::printer {
namespace {

class PrinterCategory : public std::error_category {
 public:
  const char* name() const noexcept override { return "splitprint.printer"; }
  std::string message(int value) const override {
    switch (static_cast<Errc>(value)) {
      case Errc::malformed_gcode: return "malformed G-code line";
      case Errc::checksum_mismatch: return "checksum mismatch";
      case Errc::malformed_response: return "malformed firmware response";
      case Errc::temperature_limit: return "temperature beyond the printer's limits";
      case Errc::timeout: return "the printer stopped answering";
      case Errc::resend_loop: return "the printer keeps asking for the same lines";
      case Errc::resend_out_of_history: return "the printer asked for a line no longer kept";
      case Errc::printer_reset: return "the printer restarted during the job";
      case Errc::printer_halted: return "the printer halted";
      case Errc::printer_error: return "the printer reported an error";
      case Errc::link_lost: return "the link to the printer was lost";
      case Errc::open_failed: return "cannot open the printer's port";
      case Errc::io_error: return "input/output error on the printer's port";
      case Errc::cancelled: return "the job was cancelled";
      case Errc::not_running: return "no job is running";
      case Errc::busy: return "another job is running";
    }
    return "unknown printer error";
  }
};

}  // namespace

const std::error_category& printer_category() noexcept {
  static const PrinterCategory category;
  return category;
}

std::error_code make_error_code(Errc e) noexcept { return {static_cast<int>(e), printer_category()}; }

Error make_error(Errc e, std::string message) { return Error{make_error_code(e), std::move(message)}; }

}  // namespace splitprint::printer
