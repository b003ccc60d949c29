#include "outputs.hpp"

#include <fmt/format.h>

#include "cmkf/format/output_dir.hpp"

namespace cmkf::reports::detail {

FigureBlock render_block(const Figure& figure, int number, std::string title,
                         const RenderOptions& options, std::vector<std::string>& warnings) {
  RenderResult rendered = render(figure, options);
  for (const auto& note : rendered.warnings)
    warnings.push_back(fmt::format("figure {}: {}", figure.id(), note));
  return FigureBlock{figure.id(),      number,
                     std::move(title), std::move(rendered.svg),
                     figure.caption(), "figures/" + figure.id() + ".svg"};
}

void write_document_set(const std::filesystem::path& dir, const std::vector<FigureBlock>& figures,
                        const std::vector<std::pair<std::string, std::string>>& documents) {
  io::OutputDir figure_dir(dir / "figures");
  for (const auto& f : figures) figure_dir.open(f.id + ".svg") << f.svg;
  io::OutputDir document_dir(dir);
  for (const auto& [name, text] : documents) document_dir.open(name) << text;
  // Until here a failure removes every partial file (io::OutputDir's destructor). Every file of
  // both is written out and checked before either is put in place, so a full disk leaves no
  // figures/ without the documents that link them.
  figure_dir.prepare();
  document_dir.prepare();
  figure_dir.commit();
  document_dir.commit();
}

}  // namespace cmkf::reports::detail
