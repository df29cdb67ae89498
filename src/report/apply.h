// Correcting samples with a REPORT.json (simucal apply, and apply in the
// Python module): the run (SelectRun, src/report/report.h), the units the
// samples are in (ApplyInputUnits, here), then ApplyCalibration
// (src/data/sensor_units.h).
#pragma once

#include <string>

#include "src/data/campaign.h"
#include "src/report/report.h"

namespace simucal {

// The units of samples to correct with `report` (read from report_path,
// which names it in errors):
// - in_si (--in_units si): SI (rad/s, m/s^2; rad, m/s) whatever the report says;
// - else the report's "units", the nominal conversion its parameters are
//   deviations from; a campaign_dir given (--campaign) must agree;
// - for an older report without them, campaign_dir's campaign.yaml.
// InputError when neither says them. campaign_dir empty: none.
SensorUnits ApplyInputUnits(const Report& report, const std::string& report_path, bool in_si,
                            const std::string& campaign_dir);

}  // namespace simucal
