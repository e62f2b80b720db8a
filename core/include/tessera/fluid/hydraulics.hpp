// Lumped (0-D, windkessel-type) hydraulics of the hysteroscope and the distended cavity (hydrometra).
//
// Spec hysteroscopy-framework-and-fluid.md §3.5 (the paper only says the cavity follows the valve and
// pump settings):
//   Q_in  = s_in (P_pump − P_cav) / R_in,    Q_out = s_out (P_cav − P_out) / R_out,
//   Q_leak = G_leak (P_cav − P_v),           C_cav dP_cav/dt = Q_in − Q_out − Q_leak,
//   V_cav = V_rest + C_cav P_cav  (gauge pressure).
// The ODE is linear with constant coefficients over a step, so step() integrates it exactly:
//   P(t+Δt) = P∞ + (P(t) − P∞) e^(−λΔt),  λ = (s_in/R_in + s_out/R_out + G_leak)/C_cav,
// and the flows it reports are the averages over the step, so that C ΔP = (Q_in − Q_out − Q_leak) Δt.
#pragma once

#include <string>
#include <vector>

namespace tessera::fluid {

struct HydraulicsModel {
  double inflow_resistance_Pa_s_m3 = 3.2e9;   // R_in: ≈ 250 mL/min at 100 mmHg
  double outflow_resistance_Pa_s_m3 = 4.0e9;  // R_out
  double compliance_m3_Pa = 3.75e-10;         // C_cav: ≈ 5 mL per 100 mmHg
  double outflow_pressure_Pa = 0.0;           // P_out (suction/atmosphere), gauge
  double leak_conductance_m3_Pa_s = 0.0;      // G_leak = 1/R_leak (tubal loss, intravasation)
  double venous_pressure_Pa = 0.0;            // P_v
  double rest_volume_m3 = 0.0;                // V_rest: cavity volume at P_cav = 0
  double max_cavity_pressure_Pa = 2.0e4;      // valid range of the model (150 mmHg); beyond: warning
};

// Device commands: valve openings (0 closed … 1 open) and the pump setting.
struct HydraulicsInput {
  double inflow_open = 1.0;
  double outflow_open = 1.0;
  double pump_pressure_Pa = 13332.0;  // 100 mmHg
};

struct HydraulicsState {
  double cavity_pressure_Pa = 0.0;
  double inflow_m3_s = 0.0;   // averages over the last step
  double outflow_m3_s = 0.0;
  double leak_m3_s = 0.0;
};

// Checks the model (positive resistances and compliance, finite values); throws tessera::Error.
void validate(const HydraulicsModel& model);
// Checks device commands: valve openings in [0, 1], pump pressure finite and >= 0 (NaN fails);
// throws tessera::Error naming the field.
void validate(const HydraulicsInput& commands);
// Advances the state by dt_s; appends a warning when the cavity pressure leaves the model's range or
// the pump runs against two closed valves.
HydraulicsState step_hydraulics(const HydraulicsModel& model, const HydraulicsState& state,
                                const HydraulicsInput& input, double dt_s, std::vector<std::string>* warnings);
double cavity_volume_m3(const HydraulicsModel& model, const HydraulicsState& state);
// Time constant 1/λ of the pressure response for the given valve openings (infinite when all closed).
double pressure_time_constant_s(const HydraulicsModel& model, const HydraulicsInput& input);

}  // namespace tessera::fluid
