#pragma once
// A heater of the simulated printer: a first-order thermal plant (heating towards
// ambient + max_rise at full power with time constant tau) under a proportional controller with
// feed-forward, so that it settles on its target as a tuned PID does.

namespace splitprint::printer {

struct SimHeaterModel {
  double max_rise = 300;  // °C above ambient at full power, in steady state
  double tau = 60;        // s, the plant's time constant
  double gain = 0.1;      // power per °C below target
};

class SimHeater {
 public:
  SimHeater(SimHeaterModel model, double ambient);

  // Advances the model by `seconds` of physical time.
  void update(double seconds);
  void set_target(double celsius) {
    target_ = celsius;
    settle_power();
  }
  // Switches off and lets the temperature stay where it is (a reset does not cool the hotend).
  void switch_off() { target_ = 0; power_ = 0; }

  double temperature() const { return temperature_; }
  double target() const { return target_; }
  // The heater's power as Marlin reports it after `@:`, 0 to 127.
  int power_report() const;

 private:
  void settle_power();

  SimHeaterModel model_;
  double ambient_;
  double temperature_;
  double target_ = 0;
  double power_ = 0;
};

SimHeaterModel sim_hotend_model();
SimHeaterModel sim_bed_model();

}  // namespace splitprint::printer
