// A simulated campaign as LoadCampaign would give it, without files (the
// thermal tests).
#pragma once

#include "src/data/campaign.h"
#include "src/sim/simulator.h"

namespace simucal {

inline Campaign InMemory(const SimulatedCampaign& sim) {
  Campaign c;
  c.dir = "sim";
  c.config = sim.config;
  c.plan = sim.plan;
  c.site = sim.site;
  c.truth = sim.MakeTruth();
  for (const SimulatedRun& r : sim.runs) c.runs.push_back({r.name, "sim/" + r.name + "/imu.csv", r.log, r.segments, {}});
  return c;
}

}  // namespace simucal
