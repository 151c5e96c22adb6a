#include <splitprint/printer/sim_heater.hpp>

#include <algorithm>
#include <cmath>

namespace splitprint::printer {
namespace {

// Euler steps this short are accurate to well under 0.1 °C for the time constants used here.
constexpr double kStepSeconds = 0.05;

}  // namespace

SimHeaterModel sim_hotend_model() { return {300, 60, 0.1}; }
SimHeaterModel sim_bed_model() { return {100, 200, 0.3}; }

SimHeater::SimHeater(SimHeaterModel model, double ambient)
    : model_(model), ambient_(ambient), temperature_(ambient) {}

void SimHeater::settle_power() {
  if (target_ <= 0) {
    power_ = 0;
    return;
  }
  const double feed_forward = (target_ - ambient_) / model_.max_rise;
  power_ = std::clamp(feed_forward + model_.gain * (target_ - temperature_), 0.0, 1.0);
}

void SimHeater::update(double seconds) {
  while (seconds > 0) {
    if (target_ <= 0) {
      // Unpowered cooling has a closed form; no need to step through hours of idling.
      power_ = 0;
      temperature_ = ambient_ + (temperature_ - ambient_) * std::exp(-seconds / model_.tau);
      return;
    }
    if (std::abs(temperature_ - target_) < 1e-3) {
      temperature_ = target_;
      settle_power();
      return;
    }
    const double dt = std::min(seconds, kStepSeconds);
    settle_power();
    temperature_ += dt * (model_.max_rise * power_ - (temperature_ - ambient_)) / model_.tau;
    seconds -= dt;
  }
  settle_power();
}

int SimHeater::power_report() const { return static_cast<int>(std::lround(power_ * 127)); }

}  // namespace splitprint::printer
