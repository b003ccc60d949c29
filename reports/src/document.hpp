#pragma once
/// @file document.hpp
/// A tiny document model (headings, paragraphs, tables, figures) rendered to both HTML and
/// Markdown, so that the two reports carry the same content by construction.
#include <string>
#include <variant>
#include <vector>

namespace cmkf::reports::detail {

struct Span {
  enum class Kind { kText, kBold, kCode, kLink };
  Kind kind = Kind::kText;
  std::string text;
  std::string href_html;  ///< kLink: target in report.html ("#anchor")
  std::string href_md;    ///< kLink: target in report.md ("#anchor" or "figures/x.svg")
};
using Inline = std::vector<Span>;

Span text(std::string s);
Span bold(std::string s);
Span code(std::string s);
Span link(std::string s, std::string href_html, std::string href_md);
/// A link to an anchor that exists in both documents.
Span anchor_link(std::string s, const std::string& anchor);

struct Cell {
  Inline content;
  std::string cls;  ///< "pass", "fail", "mismatch", "num", "na" (HTML class)
  int rowspan = 1;  ///< HTML rowspan; the covered cells below have `covered` set
  bool covered = false;
  std::string anchor;  ///< id attribute for the cell (HTML) / <a id> (Markdown)
};
Cell cell(std::string s, std::string cls = {});
Cell cell(Inline content, std::string cls = {});

struct Heading {
  int level = 2;
  std::string id;
  std::string text;
};
struct Paragraph {
  Inline content;
  std::string cls;  ///< HTML class
};
struct List {
  std::vector<Inline> items;
};
struct TableBlock {
  std::vector<std::string> header;
  std::vector<std::vector<Cell>> rows;
  std::string cls;
};
struct Pre {
  std::string text;
};
struct FigureBlock {
  std::string id;  ///< figure id; the HTML <figure> gets id "fig-<id>"
  int number = 0;
  std::string title;
  std::string svg;      ///< inline SVG element
  std::string caption;  ///< plain text
  std::string md_path;  ///< "figures/<id>.svg"
};
struct Banner {
  bool pass = false;
  std::string headline;
  std::vector<Inline> lines;
};

using Block = std::variant<Heading, Paragraph, List, TableBlock, Pre, FigureBlock, Banner>;

struct Document {
  std::string title;
  std::vector<Block> blocks;
};

/// Opens a section: its heading, then the paragraph that introduces it (class "note" for a
/// reading note in smaller print, empty for body text).
void add_section(Document& doc, int level, std::string id, std::string title, Inline intro,
                 std::string cls = {});

/// Self-contained HTML5: inline CSS, inline SVG, no scripts, no external references.
std::string to_html(const Document& doc);
/// GitHub-flavoured Markdown; figures as image links to their SVG files.
std::string to_markdown(const Document& doc);

/// The id of the HTML <figure> of figure `id`.
std::string figure_anchor(const std::string& id);
/// An HTML id made of [A-Za-z0-9_-] from arbitrary text, with a prefix ("req-R1.2" -> "req-R1-2").
std::string make_anchor(const std::string& prefix, const std::string& text);

}  // namespace cmkf::reports::detail
