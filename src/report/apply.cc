#include "src/report/apply.h"

#include <optional>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

SensorUnits ApplyInputUnits(const Report& report, const std::string& report_path, bool in_si,
                            const std::string& campaign_dir) {
  if (in_si) return SensorUnits{};
  // The parameters are deviations from the nominal conversion the
  // calibration was made against, so raw samples are converted to SI first.
  std::optional<SensorUnits> from_campaign;
  const std::string campaign_yaml = JoinPath(campaign_dir, "campaign.yaml");
  if (!campaign_dir.empty()) from_campaign = ReadCampaignYaml(campaign_yaml).Units();
  if (report.units) {
    if (from_campaign && !(*from_campaign == *report.units)) {
      throw InputError(campaign_yaml, 0,
                       "its units (imu.output, gyro_unit, acc_unit, nominal) differ from those " + report_path +
                           " was calibrated against; drop --campaign to use the report's");
    }
    return *report.units;
  }
  if (from_campaign) return *from_campaign;
  throw InputError(report_path, 0,
                   "records no units (\"units\"; an older simucal wrote none), so the units of --in are "
                   "unknown: give the campaign it calibrated with --campaign DIR (its "
                   "campaign.yaml says them), or --in_units si for a log in rad/s and m/s^2");
}

}  // namespace simucal
