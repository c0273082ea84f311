// The site's page and README: index.html is publish/web/index.html with the title, credit and
// licence escaped into its {{...}} slots.
#include <string>

#include "publish/site.h"
#include "publish/web_assets.h"

namespace ptm::publish {
namespace {

std::string EscapeHtml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

bool IsUrl(const std::string& text) {
  return (text.rfind("https://", 0) == 0 || text.rfind("http://", 0) == 0) &&
         text.find_first_of(" \t\r\n\"'<>") == std::string::npos;
}

void Replace(std::string* text, const std::string& slot, const std::string& value) {
  for (size_t at = text->find(slot); at != std::string::npos;
       at = text->find(slot, at + value.size()))
    text->replace(at, slot.size(), value);
}

}  // namespace

std::string IndexHtml(const PublishOptions& options) {
  std::string page(WebAssetText("index.html"));
  std::string credit = options.credit.empty() ? ""
                                              : "<span class=\"ptmkit-credit\">" +
                                                    EscapeHtml(options.credit) + "</span>";
  std::string license;
  if (!options.license.empty()) {
    const std::string shown = EscapeHtml(options.license);
    license =
        "<span class=\"ptmkit-license\">Licence: " +
        (IsUrl(options.license) ? "<a href=\"" + shown + "\" rel=\"license\">" + shown + "</a>"
                                : shown) +
        "</span>";
  }
  Replace(&page, "{{TITLE}}", EscapeHtml(options.title));
  Replace(&page, "{{CREDIT}}", credit);
  Replace(&page, "{{LICENSE}}", license);
  return page;
}

std::string SiteReadme(const PublishOptions& options, const CompactLayout& layout) {
  return options.title +
         "\n\n"
         "A relightable image (" +
         std::to_string(layout.width) + " x " + std::to_string(layout.height) +
         " pixels) published by ptmkit's `ptm publish`: open index.html through a web server.\n\n"
         "SERVING\n"
         "  Any static file server serves this folder as it is, for example\n"
         "    python3 -m http.server --bind 127.0.0.1 8000 --directory THIS_FOLDER\n"
         "  then open http://127.0.0.1:8000/ . No server-side code, no network access: the viewer\n"
         "  (ptmkit-viewer.js) and every tile are in this folder.\n\n"
         "FILE://\n"
         "  Opened straight from disk (file://) the page shows a message instead of the image in\n"
         "  Chromium, Chrome, Edge and Firefox: they refuse pages on file:// the model.json it "
         "reads\n"
         "  and the use of local images in WebGL. Safari opens it only with Develop > Disable "
         "Local\n"
         "  File Restrictions. Serve the folder instead.\n\n"
         "BROWSERS\n"
         "  Any browser with WebGL2 (Chrome/Edge 56+, Firefox 51+, Safari 15+); without WebGL2 "
         "the\n"
         "  page says so.\n\n"
         "EMBEDDING\n"
         "  In a collection page: <iframe src=\"PATH/index.html?light=0.3,0.4\" width=\"800\" "
         "height=\"600\"></iframe>\n"
         "  or, on the same site, <div id=\"rti\" style=\"height:600px\"></div>\n"
         "  <link rel=\"stylesheet\" href=\"PATH/ptmkit-viewer.css\">\n  <script "
         "src=\"PATH/ptmkit-gl.js\"></script><script src=\"PATH/ptmkit-viewer.js\"></script>\n"
         "  <script>ptmkit.mount(document.getElementById('rti'), {base: 'PATH/'});</script>\n\n"
         "LINKS TO ONE VIEW\n"
         "  index.html?light=LU,LV&mode=default|diffuse-gain|specular|normals&gain=G&kd=KD&ks=KS\n"
         "  &exponent=E&zoom=Z|fit&center=X,Y   (zoom 1: one model pixel per screen pixel; center\n"
         "  in model pixels). The address bar follows the view, so copying it links to what you "
         "see.\n\n"
         "FILES\n"
         "  model.json: the compact form (format ptmkit-compact): planes, their scale and bias,\n"
         "  how they combine; planes_N.dzi and planes_N_files/: Deep Zoom pyramids of the "
         "planes.\n" +
         (options.credit.empty() ? "" : "\nCredit: " + options.credit + "\n") +
         (options.license.empty() ? "" : "Licence: " + options.license + "\n");
}

}  // namespace ptm::publish
