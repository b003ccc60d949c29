// Integrity records of a campaign folder: what record_file measures, the shapes
// file_records_from_json refuses, and the differences check_file_records finds.
#include "cmkf/format/file_records.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/input_error.hpp"

namespace {

namespace fs = std::filesystem;
using cmkf::io::InputError;
using nlohmann::json;

class FileRecords : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cmkf_records_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "raw");
    write("ensemble.csv", "t,x\n0,1\n");
    write("raw/run_0000.csv", "abc");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  json campaign() const {
    return {{"files", cmkf::io::file_records_json({cmkf::io::record_file(dir_, "ensemble.csv"),
                                                   cmkf::io::record_file(dir_, "raw/run_0000.csv")})}};
  }
  // The message of the InputError `f` throws ("" if none).
  template <typename F>
  static std::string error_of(F&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(FileRecords, RecordMeasuresBytesLinesAndSha256) {
  const auto r = cmkf::io::record_file(dir_, "raw/run_0000.csv");
  EXPECT_EQ(r.name, "raw/run_0000.csv");
  EXPECT_EQ(r.bytes, 3u);
  EXPECT_EQ(r.lines, 0u);
  // FIPS 180-4 example "abc".
  EXPECT_EQ(r.sha256, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(cmkf::io::record_file(dir_, "ensemble.csv").lines, 2u);
  EXPECT_NE(error_of([&] { (void)cmkf::io::record_file(dir_, "nope.csv"); }).find("nope.csv:0:"),
            std::string::npos);
}

TEST_F(FileRecords, AFileRecordedAsWrittenIsRecordedAsReadBack) {
  const std::string text = "a,b\n1,2\n" + std::string(100000, 'x') + "\nend";
  cmkf::io::FileRecord written;
  {
    std::ofstream out(dir_ / "piece.csv", std::ios::binary);
    cmkf::io::RecordedWriter writer(out, "piece.csv");
    for (std::size_t at = 0; at < text.size(); at += 7777)
      writer.write(std::string_view(text).substr(at, 7777));
    written = writer.record();
  }
  EXPECT_EQ(cmkf::io::file_records_json({written}),
            cmkf::io::file_records_json({cmkf::io::record_file(dir_, "piece.csv")}));
  EXPECT_EQ(written.bytes, text.size());
  EXPECT_EQ(written.lines, 3u);
  std::ofstream empty_out(dir_ / "empty.csv", std::ios::binary);
  const cmkf::io::FileRecord empty = cmkf::io::RecordedWriter(empty_out, "empty.csv").record();
  empty_out.close();
  EXPECT_EQ(cmkf::io::file_records_json({empty}),
            cmkf::io::file_records_json({cmkf::io::record_file(dir_, "empty.csv")}));
}

TEST_F(FileRecords, MatchingFolderPassesAndEveryDifferenceIsLocated) {
  const json c = campaign();
  EXPECT_NO_THROW(cmkf::io::check_file_records(dir_, c, "campaign.json"));
  write("ensemble.csv", "t,x\n0,2\n");  // same size, other bytes
  std::string e = error_of([&] { cmkf::io::check_file_records(dir_, c, "campaign.json"); });
  EXPECT_NE(e.find("ensemble.csv:0: SHA-256"), std::string::npos) << e;
  write("ensemble.csv", "t,x\n");  // cut
  e = error_of([&] { cmkf::io::check_file_records(dir_, c, "campaign.json"); });
  EXPECT_NE(e.find("ensemble.csv:0: 4 bytes, campaign.json records 8"), std::string::npos) << e;
  write("ensemble.csv", "t,x\n0,1\n");
  fs::remove(dir_ / "raw" / "run_0000.csv");
  e = error_of([&] { cmkf::io::check_file_records(dir_, c, "campaign.json"); });
  EXPECT_NE(e.find("run_0000.csv:0: missing"), std::string::npos) << e;
  write("raw/run_0000.csv", "abc");
  // A data file the campaign did not write (here: dropped into raw/, or a record removed).
  write("raw/run_0007.csv", "t\n");
  e = error_of([&] { cmkf::io::check_file_records(dir_, c, "campaign.json"); });
  EXPECT_NE(e.find("run_0007.csv:0: not recorded in campaign.json"), std::string::npos) << e;
  fs::remove(dir_ / "raw" / "run_0007.csv");
  json fewer = c;
  fewer["files"].erase(fewer["files"].begin());
  e = error_of([&] { cmkf::io::check_file_records(dir_, fewer, "campaign.json"); });
  EXPECT_NE(e.find("ensemble.csv:0: not recorded in campaign.json"), std::string::npos) << e;
}

TEST_F(FileRecords, MalformedRecordsAreRefusedAtCampaignJson) {
  const std::string h(64, 'a');
  const auto with = [](json files) { return json{{"files", std::move(files)}}; };
  const json bad[] = {
      json::object(),
      with(json::array()),
      with(json{{"name", "x"}}),
      with(json::array({json{{"name", "../x"}, {"bytes", 1}, {"lines", 0}, {"sha256", h}}})),
      with(json::array({json{{"name", "/etc/x"}, {"bytes", 1}, {"lines", 0}, {"sha256", h}}})),
      with(json::array({json{{"name", "x"}, {"bytes", -1}, {"lines", 0}, {"sha256", h}}})),
      with(json::array({json{{"name", "x"}, {"bytes", 1}, {"lines", 0}, {"sha256", "ABC"}}})),
      with(json::array({json{{"name", "x"}, {"bytes", 1}, {"lines", 0}}})),
      with(json::array({json{{"name", "x"}, {"bytes", 1}, {"lines", 0}, {"sha256", h}, {"y", 1}}})),
  };
  for (const json& j : bad) {
    const std::string e = error_of([&] { (void)cmkf::io::file_records_from_json(j, "c.json"); });
    EXPECT_EQ(e.rfind("c.json:0: ", 0), 0u) << j.dump() << " -> " << e;
  }
}

TEST_F(FileRecords, SealRecordsTheDataFilesPresent) {
  std::ofstream(dir_ / cmkf::io::files::kCampaignJson) << R"({"format": "x"})";
  cmkf::io::seal_campaign_files(dir_);
  std::ifstream in(dir_ / cmkf::io::files::kCampaignJson);
  const json j = json::parse(in);
  EXPECT_EQ(j["format"], "x");
  const auto records = cmkf::io::file_records_from_json(j, "campaign.json");
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].name, "ensemble.csv");
  EXPECT_EQ(records[1].name, "raw/run_0000.csv");
  EXPECT_NO_THROW(cmkf::io::check_file_records(dir_, j, "campaign.json"));
}

}  // namespace
