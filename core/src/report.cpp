#include "grainlab/core/report.h"

#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <set>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/core/provenance.h"

namespace grainlab {
namespace fs = std::filesystem;

std::string htmlEscape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

HtmlReport::HtmlReport(std::string title) : mTitle(std::move(title)) {}

HtmlReport& HtmlReport::heading(const std::string& text, int level) {
  level = std::clamp(level, 1, 4);
  mBody += fmt::format("<h{0}>{1}</h{0}>\n", level, htmlEscape(text));
  return *this;
}
HtmlReport& HtmlReport::paragraph(const std::string& text) {
  mBody += "<p>" + htmlEscape(text) + "</p>\n";
  return *this;
}
HtmlReport& HtmlReport::keyValues(const std::vector<std::pair<std::string, std::string>>& rows) {
  mBody += "<table class=\"kv\">\n";
  for (const auto& [k, v] : rows) mBody += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", htmlEscape(k), htmlEscape(v));
  mBody += "</table>\n";
  return *this;
}
HtmlReport& HtmlReport::table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  mBody += "<table>\n<tr>";
  for (const auto& h : header) mBody += "<th>" + htmlEscape(h) + "</th>";
  mBody += "</tr>\n";
  for (const auto& r : rows) {
    mBody += "<tr>";
    for (const auto& c : r) mBody += "<td>" + htmlEscape(c) + "</td>";
    mBody += "</tr>\n";
  }
  mBody += "</table>\n";
  return *this;
}
HtmlReport& HtmlReport::figure(const std::string& img, const std::string& caption) {
  mImages.push_back(img);
  mBody += fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n", htmlEscape(img),
                       htmlEscape(caption), htmlEscape(caption));
  return *this;
}
HtmlReport& HtmlReport::preformatted(const std::string& text) {
  mBody += "<pre>" + htmlEscape(text) + "</pre>\n";
  return *this;
}

std::string HtmlReport::html() const {
  Provenance p = Provenance::current();
  return fmt::format(R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{0}</title>
<style>
body {{ font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }} th, td {{ border: 1px solid #ccc; padding: 4px 8px; text-align: left; }}
table.kv th {{ background: #f4f4f4; }} figure {{ display: inline-block; margin: 0.5em; vertical-align: top; }}
figure img {{ max-width: 520px; border: 1px solid #ddd; }} figcaption {{ font-size: 0.9em; color: #555; max-width: 520px; }}
pre {{ background: #f7f7f7; padding: 0.6em; overflow-x: auto; }} footer {{ color: #888; font-size: 0.8em; margin-top: 2em; }}
</style></head><body>
<h1>{0}</h1>
{1}<footer>grainlab {2} &middot; {3} &middot; <code>{4}</code></footer>
</body></html>
)",
                     htmlEscape(mTitle), mBody, htmlEscape(p.version), htmlEscape(p.created), htmlEscape(p.commandLine));
}

void HtmlReport::write(const std::string& path) const {
  fs::path dir = fs::path(path).parent_path();
  for (const auto& img : mImages)
    if (!fs::exists(dir / img)) throwIo((dir / img).string(), "report references an image that does not exist");
  writeTextFileAtomic(path, html());
}

namespace {
std::string numberText(const Json& v) {
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}
}  // namespace

std::string buildRunReport(const std::string& runDir) {
  fs::path dir(runDir);
  fs::path summaryPath = dir / "summary.json";
  if (!fs::is_directory(dir)) throwIo(runDir, "run folder does not exist");
  if (!fs::exists(summaryPath)) throwIo(summaryPath.string(), "no summary.json in the run folder (not a grainlab run?)");
  Json s = readJsonFile(summaryPath.string());
  HtmlReport r(s.value("title", std::string("grainlab run ") + dir.filename().string()));
  if (s.contains("summary") && s["summary"].is_string()) r.paragraph(s["summary"].get<std::string>());
  if (s.contains("key_numbers") && s["key_numbers"].is_object()) {
    r.heading("Key numbers");
    std::vector<std::pair<std::string, std::string>> rows;
    for (auto it = s["key_numbers"].begin(); it != s["key_numbers"].end(); ++it) rows.emplace_back(it.key(), numberText(it.value()));
    r.keyValues(rows);
  }
  std::set<std::string> shown;
  if (s.contains("figures") && s["figures"].is_array() && !s["figures"].empty()) {
    r.heading("Figures");
    for (const auto& f : s["figures"]) {
      std::string file = f.value("file", std::string());
      if (file.empty() || !fs::exists(dir / file)) continue;
      r.figure(file, f.value("caption", file));
      shown.insert(file);
    }
  }
  std::vector<std::string> extra;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png" && !shown.count(e.path().filename().string()))
      extra.push_back(e.path().filename().string());
  std::sort(extra.begin(), extra.end());
  if (!extra.empty()) {
    r.heading("Other figures");
    for (const auto& f : extra) r.figure(f, f);
  }
  if (s.contains("outputs") && s["outputs"].is_array()) {
    r.heading("Output files");
    std::vector<std::vector<std::string>> rows;
    for (const auto& o : s["outputs"]) {
      std::string file = o.value("file", std::string());
      std::error_code ec;
      auto size = fs::exists(dir / file) ? fs::file_size(dir / file, ec) : 0;
      rows.push_back({file, o.value("what", std::string()), fs::exists(dir / file) ? fmt::format("{} B", size) : "missing"});
    }
    r.table({"file", "what", "size"}, rows);
  }
  if (s.contains("paraview") && s["paraview"].is_string()) {
    r.heading("Viewing in ParaView");
    r.preformatted(s["paraview"].get<std::string>());
  }
  std::string out = (dir / "report.html").string();
  r.write(out);
  return out;
}

}  // namespace grainlab
