#pragma once
// The context the partition procedures' tests run them in: θcrit and the model's size, the rest
// (strict tolerance, no pool) as ProcedureContext leaves it.

#include "../../core/src/partition/procedures.hpp"

namespace splitprint::test {

inline core::partition::ProcedureContext procedure_context(double theta_crit_deg, double model_size) {
  core::partition::ProcedureContext ctx;
  ctx.theta_crit_deg = theta_crit_deg;
  ctx.model_size = model_size;
  return ctx;
}

}  // namespace splitprint::test
