// Standard calibration plans (issue: designing a campaign, item 3): the
// paper's program (method.md section 4) and its variants, built with
// StaticStep and RotationStep. Durations are not part of a plan (contract:
// plan.yaml has none); they are the bench's settings (simulate and plan
// evaluate --static_s, --turn_s). A longer average of an attitude is
// obtained with `repeats` (the attitude set up again) or --static_s.
#pragma once

#include <array>
#include <string>

#include "src/plan/plan.h"

namespace simucal {

struct StandardPlanOptions {
  bool up_down = true;          // A1-A6: every axis up and down
  bool pairs = true;            // A7-A9: the symmetric pairs x'/y', x'/z', y'/z'
  bool mirrored_pairs = false;  // A10-A12: the pairs mirrored (the other axis above)
  std::array<bool, 3> series = {{true, true, true}};  // S1 (north X, up Y), S2, S3
  int repeats = 1;              // each set-up attitude set up this many times (id suffix r2, r3 ...)
  // Each series continues with two 180-degree turns about east (R4, R5;
  // statics P4, P5): horizontal turns about a third axis, for the extended
  // terms' size effect and time offset (issue 16).
  bool east_turns = false;
};

// The plan of these options.
Plan StandardPlan(const StandardPlanOptions& options);

// The paper's program: nine attitudes A1..A9 and three rotation series
// S1..S3 of three 180-degree turns each (method.md section 4); the
// default options.
Plan DefaultPlan();

// "paper", "no-pairs", "no-series1", "mirrored-pairs", "double-attitudes",
// "extended" (mirrored pairs and east turns: every extended term observed);
// throws InputError naming the known variants for another name.
StandardPlanOptions StandardPlanVariant(const std::string& name);
const char* StandardPlanVariantNames();

}  // namespace simucal
