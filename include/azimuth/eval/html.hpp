// HTML for the reports (host side): every text that goes into HTML or SVG passes through
// escapeXml; tables are built as HtmlTable and pages as HtmlPage, which stand alone (inline CSS,
// no scripts, no network) and print well.
#pragma once

#include <string>
#include <vector>

namespace azimuth::eval {

/// Escapes & < > " ' for HTML and SVG text and attribute values.
std::string escapeXml(const std::string& text);

struct HtmlCell {
  std::string text;
  bool best = false;       ///< marked as the best of its row
  bool numeric = false;    ///< right-aligned
  bool reference = false;  ///< a published / printed value, not computed here (styled apart)
};

struct HtmlTable {
  std::string caption;              ///< e.g. "Table 5: maximum heading error [deg]"
  std::vector<std::string> header;  ///< column headings
  std::vector<std::vector<HtmlCell>> rows;
  std::string note;  ///< a paragraph under the table (its reading)
};

std::string toHtml(const HtmlTable& t);

/// A figure: one or more images side by side, numbered and titled.
std::string figureHtml(const std::string& caption, const std::vector<std::string>& images,
                       const std::string& note = "");

struct HtmlPage {
  std::string title;
  std::string body;  ///< HTML built from the functions above (already escaped)
  void h2(const std::string& text) { body += "<h2>" + escapeXml(text) + "</h2>\n"; }
  void h3(const std::string& text) { body += "<h3>" + escapeXml(text) + "</h3>\n"; }
  void paragraph(const std::string& text) { body += "<p>" + escapeXml(text) + "</p>\n"; }
  void raw(const std::string& html) { body += html; }
  std::string str() const;
};

}  // namespace azimuth::eval
