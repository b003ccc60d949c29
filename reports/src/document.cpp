#include "document.hpp"

#include <fmt/format.h>

#include "cmkf/reports/svg_plot.hpp"

namespace cmkf::reports::detail {

Span text(std::string s) { return {Span::Kind::kText, std::move(s), {}, {}}; }
Span bold(std::string s) { return {Span::Kind::kBold, std::move(s), {}, {}}; }
Span code(std::string s) { return {Span::Kind::kCode, std::move(s), {}, {}}; }
Span link(std::string s, std::string href_html, std::string href_md) {
  return {Span::Kind::kLink, std::move(s), std::move(href_html), std::move(href_md)};
}
Span anchor_link(std::string s, const std::string& anchor) {
  return link(std::move(s), "#" + anchor, "#" + anchor);
}

Cell cell(std::string s, std::string cls) {
  Cell c;
  c.content.push_back(text(std::move(s)));
  c.cls = std::move(cls);
  return c;
}
Cell cell(Inline content, std::string cls) {
  Cell c;
  c.content = std::move(content);
  c.cls = std::move(cls);
  return c;
}

std::string figure_anchor(const std::string& id) { return "fig-" + id; }

std::string make_anchor(const std::string& prefix, const std::string& s) {
  std::string out = prefix;
  for (const char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    out += ok ? c : '-';
  }
  return out;
}

namespace {

// ---------------------------------------------------------------------------------------------
// HTML
// ---------------------------------------------------------------------------------------------

// Print rules: figures and table rows never split across pages (break-inside), headings stay
// with what follows; colours are kept when printing so the verdict and pass/fail cells remain
// visible on paper.
constexpr const char* kCss = R"(:root{color-scheme:light}
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;font-size:14px;line-height:1.45;color:#111;background:#fff;max-width:1120px;margin:0 auto;padding:16px 28px}
h1{font-size:1.6em;margin:.4em 0}
h2{font-size:1.3em;border-bottom:2px solid #ccc;padding-bottom:2px;margin-top:1.6em;break-after:avoid;page-break-after:avoid}
h3{font-size:1.1em;margin-top:1.2em;break-after:avoid;page-break-after:avoid}
.banner{border:3px solid;border-radius:6px;padding:10px 16px;margin:12px 0}
.banner.pass{background:#e3f4e8;border-color:#1b7a3a}
.banner.fail{background:#fbe4e4;border-color:#a40e26}
.banner .headline{font-size:1.5em;font-weight:bold;margin:0 0 4px 0}
.banner p{margin:2px 0}
table{border-collapse:collapse;margin:8px 0 14px 0;font-size:.9em}
th,td{border:1px solid #b9b9b9;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eeeeee}
tr{break-inside:avoid;page-break-inside:avoid}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.pass{background:#e3f4e8;color:#114d25;font-weight:bold}
td.fail{background:#fbe4e4;color:#7a0a1c;font-weight:bold}
td.mismatch{background:#fff1c2}
td.na{color:#666}
td.nowrap,td code{white-space:nowrap;word-break:normal}
table.matrix{font-size:.82em}
table.matrix td:first-child{min-width:17em}
table.matrix td:nth-child(2){min-width:7em}
code,pre{font-family:"DejaVu Sans Mono",Menlo,Consolas,monospace;font-size:.92em}
code{background:#f3f3f3;padding:0 3px;word-break:break-all}
pre{background:#f3f3f3;padding:8px;white-space:pre-wrap;word-break:break-all;border:1px solid #ddd}
figure{margin:18px 0;break-inside:avoid;page-break-inside:avoid}
figure svg{display:block;max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.92em;margin-top:4px;max-width:900px}
p.note{color:#444;font-size:.92em}
nav ol{margin:4px 0}
a{color:#0b4f8a}
@page{margin:14mm}
@media print{body{max-width:none;padding:0;font-size:11px}a{color:inherit;text-decoration:none}.banner,td.pass,td.fail,td.mismatch{-webkit-print-color-adjust:exact;print-color-adjust:exact}}
)";

std::string esc(const std::string& s) { return xml_escape(s); }

std::string md_escape(const std::string& s);  // Markdown section below
std::string md_code(const std::string& s);

enum class Markup { kHtml, kMarkdown };

// Both renderings of each span kind side by side, so that a new kind is given both.
std::string render_inline(const Inline& content, Markup m) {
  const bool html = m == Markup::kHtml;
  std::string out;
  for (const auto& s : content) {
    switch (s.kind) {
      case Span::Kind::kText:
        out += html ? esc(s.text) : md_escape(s.text);
        break;
      case Span::Kind::kBold:
        out += html ? "<strong>" + esc(s.text) + "</strong>" : "**" + md_escape(s.text) + "**";
        break;
      case Span::Kind::kCode:
        out += html ? "<code>" + esc(s.text) + "</code>" : md_code(s.text);
        break;
      case Span::Kind::kLink:
        out += html ? "<a href=\"" + esc(s.href_html) + "\">" + esc(s.text) + "</a>"
                    : "[" + md_escape(s.text) + "](" + s.href_md + ")";
        break;
    }
  }
  return out;
}

std::string html_inline(const Inline& content) { return render_inline(content, Markup::kHtml); }

std::string html_block(const Block& b) {
  std::string out;
  if (const auto* h = std::get_if<Heading>(&b)) {
    out += fmt::format("<h{0}{1}>{2}</h{0}>\n", h->level,
                       h->id.empty() ? std::string() : " id=\"" + esc(h->id) + "\"", esc(h->text));
  } else if (const auto* p = std::get_if<Paragraph>(&b)) {
    out += "<p" + (p->cls.empty() ? std::string() : " class=\"" + esc(p->cls) + "\"") + ">" +
           html_inline(p->content) + "</p>\n";
  } else if (const auto* l = std::get_if<List>(&b)) {
    out += "<ul>\n";
    for (const auto& item : l->items) out += "<li>" + html_inline(item) + "</li>\n";
    out += "</ul>\n";
  } else if (const auto* t = std::get_if<TableBlock>(&b)) {
    out += "<table" + (t->cls.empty() ? std::string() : " class=\"" + esc(t->cls) + "\"") +
           ">\n<thead><tr>";
    for (const auto& name : t->header) out += "<th>" + esc(name) + "</th>";
    out += "</tr></thead>\n<tbody>\n";
    for (const auto& row : t->rows) {
      out += "<tr>";
      for (const auto& c : row) {
        if (c.covered) continue;
        out += "<td";
        if (!c.anchor.empty()) out += " id=\"" + esc(c.anchor) + "\"";
        if (!c.cls.empty()) out += " class=\"" + esc(c.cls) + "\"";
        if (c.rowspan > 1) out += fmt::format(" rowspan=\"{}\"", c.rowspan);
        out += '>';
        out += html_inline(c.content);
        out += "</td>";
      }
      out += "</tr>\n";
    }
    out += "</tbody>\n</table>\n";
  } else if (const auto* pre = std::get_if<Pre>(&b)) {
    out += "<pre>" + esc(pre->text) + "</pre>\n";
  } else if (const auto* f = std::get_if<FigureBlock>(&b)) {
    out += "<figure id=\"" + esc(figure_anchor(f->id)) + "\">\n";
    out += f->svg;
    if (out.back() != '\n') out += '\n';
    out += fmt::format("<figcaption><strong>Figure {}. {}</strong> {}</figcaption>\n</figure>\n",
                       f->number, esc(f->title), esc(f->caption));
  } else if (const auto* ban = std::get_if<Banner>(&b)) {
    out +=
        fmt::format("<section class=\"banner {}\" id=\"verdict\">\n", ban->pass ? "pass" : "fail");
    out += "<p class=\"headline\">" + esc(ban->headline) + "</p>\n";
    for (const auto& line : ban->lines) out += "<p>" + html_inline(line) + "</p>\n";
    out += "</section>\n";
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Markdown
// ---------------------------------------------------------------------------------------------

// Escapes Markdown punctuation that would otherwise start emphasis, code, links, HTML or a
// table cell boundary. Newlines become spaces: every inline here is a single line.
std::string md_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '\\':
      case '`':
      case '*':
      case '_':
      case '[':
      case ']':
      case '|':
      case '#':
        out += '\\';
        out += c;
        break;
      case '<':  // entities rather than backslashes: no raw '<' (tag) ever reaches the output
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '\n':
      case '\r':
        out += ' ';
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string md_code(const std::string& s) {
  std::string body;
  for (const char c : s)
    body += (c == '|') ? std::string("\\|") : (c == '\n' ? " " : std::string(1, c));
  const std::string fence = body.find('`') == std::string::npos ? "`" : "`` ";
  const std::string close = fence == "`" ? "`" : " ``";
  return fence + body + close;
}

std::string md_inline(const Inline& content) { return render_inline(content, Markup::kMarkdown); }

std::string md_block(const Block& b) {
  std::string out;
  if (const auto* h = std::get_if<Heading>(&b)) {
    if (!h->id.empty()) out += "<a id=\"" + h->id + "\"></a>\n\n";
    out += std::string(static_cast<std::size_t>(h->level), '#') + " " + md_escape(h->text) + "\n\n";
  } else if (const auto* p = std::get_if<Paragraph>(&b)) {
    out += md_inline(p->content) + "\n\n";
  } else if (const auto* l = std::get_if<List>(&b)) {
    for (const auto& item : l->items) out += "- " + md_inline(item) + "\n";
    out += "\n";
  } else if (const auto* t = std::get_if<TableBlock>(&b)) {
    out += "|";
    for (const auto& name : t->header) out += " " + md_escape(name) + " |";
    out += "\n|";
    for (std::size_t i = 0; i < t->header.size(); ++i) out += " --- |";
    out += "\n";
    for (const auto& row : t->rows) {
      out += "|";
      for (const auto& c : row) {
        std::string content = c.covered ? std::string() : md_inline(c.content);
        // Markdown has no cell colours: say the class in words where it carries meaning.
        if (!c.covered && c.cls == "mismatch") content = "**≠** " + content;
        if (!c.covered && !c.anchor.empty()) content = "<a id=\"" + c.anchor + "\"></a>" + content;
        out += " " + content + " |";
      }
      out += "\n";
    }
    out += "\n";
  } else if (const auto* pre = std::get_if<Pre>(&b)) {
    std::string fence = "```";
    while (pre->text.find(fence) != std::string::npos) fence += '`';
    out += fence + "\n" + pre->text + (pre->text.empty() || pre->text.back() != '\n' ? "\n" : "") +
           fence + "\n\n";
  } else if (const auto* f = std::get_if<FigureBlock>(&b)) {
    out += "<a id=\"" + figure_anchor(f->id) + "\"></a>\n\n";
    out += fmt::format("![Figure {}. {}]({})\n\n", f->number, md_escape(f->title), f->md_path);
    out += fmt::format("**Figure {}. {}** {}\n\n", f->number, md_escape(f->title),
                       md_escape(f->caption));
  } else if (const auto* ban = std::get_if<Banner>(&b)) {
    out += "> **" + md_escape(ban->headline) + "**\n>\n";
    for (const auto& line : ban->lines) out += "> " + md_inline(line) + "  \n";
    out += "\n";
  }
  return out;
}

}  // namespace

void add_section(Document& doc, int level, std::string id, std::string title, Inline intro,
                 std::string cls) {
  doc.blocks.emplace_back(Heading{level, std::move(id), std::move(title)});
  doc.blocks.emplace_back(Paragraph{std::move(intro), std::move(cls)});
}

std::string to_html(const Document& doc) {
  std::string out;
  out += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  out += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  out += "<title>" + esc(doc.title) + "</title>\n<style>\n" + kCss + "</style>\n</head>\n<body>\n";
  out += "<h1>" + esc(doc.title) + "</h1>\n";
  for (const auto& b : doc.blocks) out += html_block(b);
  out += "</body>\n</html>\n";
  return out;
}

std::string to_markdown(const Document& doc) {
  std::string out = "# " + md_escape(doc.title) + "\n\n";
  for (const auto& b : doc.blocks) out += md_block(b);
  // Exactly one trailing newline.
  while (out.size() > 1 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n')
    out.pop_back();
  return out;
}

}  // namespace cmkf::reports::detail
