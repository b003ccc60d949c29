#pragma once
// Synthetic campaign directories for the reports tests, written in the one campaign format:
// campaign.json with io::CampaignInfo::model_json(), every CSV header from the format's header
// builders, evidence.json through io::Evidence::to_json(). The numbers are made up but shaped
// like a correct filter's (NEES ~ n, NIS ~ m, estimates converging to the truth), so that a
// report or comparison of them has something to show; `fail` inflates the early NEES.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/evidence_format.hpp"

namespace cmkf::reports::testing {

struct SyntheticCampaign {
  std::string kind = "seed";  ///< "seed" or "model"
  std::string name = "seed";
  io::CampaignLayout layout;
  std::vector<double> theta_true, theta0;  ///< per parameter
  bool filter_R_differs = false;           ///< the filter's R is not the truth's
  std::string estimator = "cm";
  bool adaptive = true;
  int runs = 20;
  std::uint64_t seed = 7;
  std::uint64_t data_seed = 20261213;  ///< the made-up numbers' RNG
  double duration = 600.0;
  double dt = 0.1;
  int measure_every = 1;
  double record = 5.0;  ///< ensemble.csv spacing [s]
  double raw_dt = 1.0;  ///< raw file spacing [s]
  int raw_runs = 3;
  std::vector<double> checkpoints = {150.0, 300.0, 600.0};
  bool fail = false;  ///< NEES far above its region during the first third, verdict fail
  bool power = true;
  bool blocks = true;
  std::string statement_suffix;  ///< appended to R-NEES's statement (escaping tests)
  nlohmann::json config;         ///< campaign.json's display-only "config"
};

/// The seed scenario's layout and values (campaign_format.hpp's seed column scheme), with the
/// seed's configuration (R_diag mismatch in the filter) for the parameter table.
SyntheticCampaign seed_campaign();
/// A model file's campaign: 3 states (pos, vel, drift), 1 measurement (pos_fix), 2 noise
/// parameters (q_acc, q_drift), a measurement every 2nd step, the filter's R differing.
SyntheticCampaign model_campaign();

/// The CampaignInfo the campaign.json of `s` carries.
io::CampaignInfo campaign_info(const SyntheticCampaign& s);

/// Writes DIR/campaign.json, ensemble.csv, runs.csv, blocks.csv, raw/, evidence.json and
/// power/power.json as `s` says.
void write_campaign(const std::filesystem::path& dir, const SyntheticCampaign& s);

/// Records DIR/campaign.json as it is now as what DIR/evidence.json judged (after a test
/// reseals an edited campaign, so that the check behind the evidence's records is reached).
void rejudge(const std::filesystem::path& dir);

std::string read_file(const std::filesystem::path& p);
void write_file(const std::filesystem::path& p, const std::string& text);

}  // namespace cmkf::reports::testing
