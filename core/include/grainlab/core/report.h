/// @file report.h
/// @brief Self-contained HTML reports: headings, paragraphs, key-number tables, figures, file lists.
/// Images are referenced by relative path (the report sits beside its PNGs); text is HTML-escaped.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "grainlab/core/json.h"

namespace grainlab {

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);
  HtmlReport& heading(const std::string& text, int level = 2);
  HtmlReport& paragraph(const std::string& text);
  /// Two-column table of key numbers.
  HtmlReport& keyValues(const std::vector<std::pair<std::string, std::string>>& rows);
  /// A general table with a header row.
  HtmlReport& table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  /// A figure: image path relative to the report's folder, with a caption.
  HtmlReport& figure(const std::string& relativeImage, const std::string& caption);
  HtmlReport& preformatted(const std::string& text);
  std::string html() const;
  /// Writes atomically; throws Io error if any referenced image is missing beside `path`.
  void write(const std::string& path) const;
  const std::vector<std::string>& images() const { return mImages; }

 private:
  std::string mTitle;
  std::string mBody;
  std::vector<std::string> mImages;
};

std::string htmlEscape(const std::string& s);

/// Builds RUN_DIR/report.html from what a grainlab run left there: summary.json ("title", "summary"
/// paragraph, "key_numbers" object, "figures" array of {file, caption}, "outputs" array of {file, what}),
/// and any further PNG files. Returns the report path. Io error if RUN_DIR has no summary.json.
std::string buildRunReport(const std::string& runDir);

}  // namespace grainlab
