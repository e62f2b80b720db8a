#include "tessera/fluid/hydraulics.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "tessera/common/error.hpp"

namespace tessera::fluid {

namespace {
void require(bool ok, const char* field, const char* message) {
  if (!ok) throw Error(message, {"", 0, field, -1});
}
}  // namespace

void validate(const HydraulicsModel& m) {
  require(m.inflow_resistance_Pa_s_m3 > 0 && std::isfinite(m.inflow_resistance_Pa_s_m3), "inflow_resistance_Pa_s_m3", "must be positive");
  require(m.outflow_resistance_Pa_s_m3 > 0 && std::isfinite(m.outflow_resistance_Pa_s_m3), "outflow_resistance_Pa_s_m3", "must be positive");
  require(m.compliance_m3_Pa > 0 && std::isfinite(m.compliance_m3_Pa), "compliance_m3_Pa", "must be positive");
  require(m.leak_conductance_m3_Pa_s >= 0 && std::isfinite(m.leak_conductance_m3_Pa_s), "leak_conductance_m3_Pa_s", "must be >= 0");
  require(std::isfinite(m.outflow_pressure_Pa), "outflow_pressure_Pa", "must be finite");
  require(std::isfinite(m.venous_pressure_Pa), "venous_pressure_Pa", "must be finite");
  require(m.rest_volume_m3 >= 0 && std::isfinite(m.rest_volume_m3), "rest_volume_m3", "must be >= 0");
  require(m.max_cavity_pressure_Pa > 0, "max_cavity_pressure_Pa", "must be positive");
}

void validate(const HydraulicsInput& c) {
  require(c.inflow_open >= 0 && c.inflow_open <= 1, "inflow_open", "valve opening must be in [0, 1]");
  require(c.outflow_open >= 0 && c.outflow_open <= 1, "outflow_open", "valve opening must be in [0, 1]");
  require(c.pump_pressure_Pa >= 0 && std::isfinite(c.pump_pressure_Pa), "pump_pressure_Pa",
          "pump pressure must be >= 0 and finite");
}

double pressure_time_constant_s(const HydraulicsModel& m, const HydraulicsInput& in) {
  const double g = in.inflow_open / m.inflow_resistance_Pa_s_m3 + in.outflow_open / m.outflow_resistance_Pa_s_m3 +
                   m.leak_conductance_m3_Pa_s;
  return g > 0.0 ? m.compliance_m3_Pa / g : std::numeric_limits<double>::infinity();
}

HydraulicsState step_hydraulics(const HydraulicsModel& m, const HydraulicsState& s, const HydraulicsInput& in,
                                double dt_s, std::vector<std::string>* warnings) {
  const double g_in = in.inflow_open / m.inflow_resistance_Pa_s_m3;
  const double g_out = in.outflow_open / m.outflow_resistance_Pa_s_m3;
  const double g_leak = m.leak_conductance_m3_Pa_s;
  const double g = g_in + g_out + g_leak;
  const double p0 = s.cavity_pressure_Pa;
  HydraulicsState next = s;
  double p_mean = p0;  // time average of P_cav over the step
  if (g > 0.0) {
    const double p_inf = (g_in * in.pump_pressure_Pa + g_out * m.outflow_pressure_Pa + g_leak * m.venous_pressure_Pa) / g;
    const double x = g * dt_s / m.compliance_m3_Pa;  // λΔt
    const double decay = std::exp(-x);
    next.cavity_pressure_Pa = p_inf + (p0 - p_inf) * decay;
    // ∫ e^(−λt) dt / Δt = (1 − e^(−x))/x, by its series where x is tiny (no cancellation).
    const double frac = x > 1e-8 ? -std::expm1(-x) / x : 1.0 - 0.5 * x;
    p_mean = p_inf + (p0 - p_inf) * frac;
  }
  next.inflow_m3_s = g_in * (in.pump_pressure_Pa - p_mean);
  next.outflow_m3_s = g_out * (p_mean - m.outflow_pressure_Pa);
  next.leak_m3_s = g_leak * (p_mean - m.venous_pressure_Pa);
  if (warnings) {
    if (std::abs(next.cavity_pressure_Pa) > m.max_cavity_pressure_Pa) {
      std::ostringstream w;
      w << "cavity pressure " << next.cavity_pressure_Pa << " Pa is outside the model's range ±"
        << m.max_cavity_pressure_Pa << " Pa (lumped compliance no longer valid)";
      warnings->push_back(w.str());
    }
    if (g == 0.0 && in.pump_pressure_Pa > 0.0)
      warnings->push_back("pump on with all valves closed: no flow, cavity pressure held constant");
  }
  return next;
}

double cavity_volume_m3(const HydraulicsModel& m, const HydraulicsState& s) {
  return m.rest_volume_m3 + m.compliance_m3_Pa * s.cavity_pressure_Pa;
}

}  // namespace tessera::fluid
