// The live page: one self-contained HTML document (no external scripts, styles or fonts), made
// of src/live/page/live.html, live.css and live.js, embedded at build time (cmake/embed.cmake).
// The HTML file links the other two, so the three open as they are from the source tree; here
// the links are replaced by their contents.
#include <string>

#include "azimuth/live/server.hpp"

namespace azimuth::assets {
extern const char kLiveHtml[];
extern const char kLiveCss[];
extern const char kLiveJs[];
}  // namespace azimuth::assets

namespace azimuth::live {

namespace {
void inlineInto(std::string& page, const std::string& link, const std::string& element,
                const char* content) {
  const auto at = page.find(link);
  if (at != std::string::npos)
    page.replace(at, link.size(), "<" + element + ">\n" + content + "</" + element + ">");
}
}  // namespace

const std::string& livePage() {
  static const std::string kPage = [] {
    std::string page = assets::kLiveHtml;
    inlineInto(page, "<link rel=\"stylesheet\" href=\"live.css\">", "style", assets::kLiveCss);
    inlineInto(page, "<script src=\"live.js\"></script>", "script", assets::kLiveJs);
    return page;
  }();
  return kPage;
}

}  // namespace azimuth::live
