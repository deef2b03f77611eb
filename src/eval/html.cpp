#include "azimuth/eval/html.hpp"

namespace azimuth::assets {
extern const char kReportCss[];  // src/eval/report.css, embedded at build time
}  // namespace azimuth::assets

namespace azimuth::eval {

std::string escapeXml(const std::string& text) {
  std::string o;
  o.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&#39;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string toHtml(const HtmlTable& t) {
  std::string o = "<table>\n";
  if (!t.caption.empty()) o += "<caption>" + escapeXml(t.caption) + "</caption>\n";
  o += "<thead><tr>";
  for (const auto& h : t.header) o += "<th>" + escapeXml(h) + "</th>";
  o += "</tr></thead>\n<tbody>\n";
  for (const auto& row : t.rows) {
    o += "<tr>";
    for (const auto& c : row) {
      std::string cls;
      if (c.numeric) cls += " num";
      if (c.best) cls += " best";
      if (c.reference) cls += " ref";
      o += cls.empty() ? "<td>" : "<td class='" + cls.substr(1) + "'>";
      o += escapeXml(c.text);
      if (c.best) o += " <span class='mark' title='best of the row'>&#9733;</span>";
      o += "</td>";
    }
    o += "</tr>\n";
  }
  o += "</tbody></table>\n";
  if (!t.note.empty()) o += "<p class='reading'>" + escapeXml(t.note) + "</p>\n";
  return o;
}

std::string figureHtml(const std::string& caption, const std::vector<std::string>& images,
                       const std::string& note) {
  std::string o = "<figure>\n<div class='panels'>";
  for (const auto& src : images)
    o += "<img src='" + escapeXml(src) + "' alt='" + escapeXml(caption) + "'>";
  o += "</div>\n<figcaption>" + escapeXml(caption) + "</figcaption>\n";
  if (!note.empty()) o += "<p class='reading'>" + escapeXml(note) + "</p>\n";
  o += "</figure>\n";
  return o;
}

std::string HtmlPage::str() const {
  return "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>\n"
         "<meta name='viewport' content='width=device-width, initial-scale=1'>\n"
         "<title>" +
         escapeXml(title) +
         "</title>\n"
         "<style>\n" +
         std::string(assets::kReportCss) +
         "</style></head>\n<body>\n<h1>" +
         escapeXml(title) + "</h1>\n" + body + "</body></html>\n";
}

}  // namespace azimuth::eval
