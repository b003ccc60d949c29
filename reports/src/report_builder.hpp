#pragma once
/// @file report_builder.hpp
/// The report document, section by section (internal to the reports module): the banner and
/// plain-language summary (report_summary.cpp), configuration and provenance
/// (report_configuration.cpp), traceability matrix and estimates (report_matrix.cpp), figures,
/// power study and input files (report_sections.cpp).
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "document.hpp"
#include "figures.hpp"
#include "inputs.hpp"
#include "json_doc.hpp"
#include "report_facts.hpp"

namespace cmkf::reports::detail {

struct Builder {
  const Inputs& in;
  double alpha;
  const std::vector<RequirementStatus>& reqs;
  const std::map<std::string, int>& figure_numbers;  // id -> figure number
  const std::vector<FigureBlock>& figure_blocks;
  const FigureSet& figure_set;
  std::vector<std::string>& warnings;
  Document doc{};
  // Anchors by (prefix, id): ids are free text, so two of them may sanitise to the same anchor;
  // the later one gets a numeric suffix.
  std::map<std::string, std::string> anchors{};
  std::set<std::string> used_anchors{};

  const std::string& anchor(const std::string& prefix, const std::string& id);
  [[nodiscard]] JsonView campaign_root() const { return JsonView::root(in.campaign.doc); }
  [[nodiscard]] JsonView run_root() const { return JsonView::root(in.campaign.run); }
  [[nodiscard]] Inline figure_link(const std::string& id) const;
  [[nodiscard]] std::size_t failed_count() const;
  [[nodiscard]] std::string campaign_size() const;

  // report_summary.cpp
  void banner();
  void contents();
  void summary();
  // report_configuration.cpp
  void configuration();
  // report_matrix.cpp
  void traceability();
  void estimates();
  // report_sections.cpp
  void figures();
  void power();
  void files();

 private:
  void model_table();
  void matrix_table();
  void seed_parameter_table(const JsonView& config);
  void provenance();
  void what_was_tested();
  void failed_list();
  void time_behaviour();
  void estimates_summary();
};

/// `find` along a path of object keys, nullopt where one is missing or not an object.
std::optional<JsonView> find_path(const JsonView& root, std::initializer_list<const char*> keys);
/// The value's display text, or `fallback`.
std::string text_or(const std::optional<JsonView>& v, const std::string& fallback);

}  // namespace cmkf::reports::detail
