// A campaign folder written whole or not at all (campaign_io.h).
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"

namespace simucal {

namespace fs = std::filesystem;

void WriteCampaignFolder(const std::string& dir, const std::function<void(const std::string& tmp)>& fill) {
  const fs::path target(dir);
  if (fs::exists(target / "campaign.yaml")) {
    throw InputError(dir, 0, "already holds a campaign (campaign.yaml); choose another --out");
  }
  if (fs::exists(target) && !fs::is_directory(target)) {
    throw InputError(dir, 0, "exists and is not a folder");
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent.string(), 0, "cannot create folder: " + ec.message());
  const fs::path tmp = parent / (target.filename().string() + ".partial." + std::to_string(getpid()));
  fs::remove_all(tmp, ec);
  try {
    fs::create_directories(tmp);
    fill(tmp.string());
    if (fs::exists(target)) {
      // An existing folder without a campaign: the files are moved in, once
      // it is sure that none of them is there already.
      for (const auto& entry : fs::directory_iterator(tmp)) {
        if (fs::exists(target / entry.path().filename())) {
          throw InputError(dir, 0, "already holds " + entry.path().filename().string() + "; choose another --out");
        }
      }
      for (const auto& entry : fs::directory_iterator(tmp)) {
        fs::rename(entry.path(), target / entry.path().filename());
      }
      fs::remove_all(tmp);
    } else {
      fs::rename(tmp, target);
    }
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    throw InputError(dir, 0, std::string("cannot write the campaign: ") + e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace simucal
