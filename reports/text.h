// Small text helpers shared by the report writers: number formatting, escaping, base64.
#pragma once

#include <string>
#include <string_view>

namespace grop::reports {

// Fixed-point with `digits` decimals ("%.*f"); `missing` for NaN or infinity.
std::string Fixed(double v, int digits, std::string_view missing = "");
// Three significant digits for p-values: "p=0.0312", "p<1e-6", "p=1".
std::string FormatP(double p);
// RFC 4180 field: quoted when it holds a comma, quote, CR or LF.
std::string CsvField(std::string_view s);
// LaTeX text mode: escapes \ & % $ # _ { } ~ ^.
std::string LatexEscape(std::string_view s);
// HTML text and attribute values: escapes & < > " '.
std::string HtmlEscape(std::string_view s);
// Markdown table cell: escapes | and backslash-sensitive characters that would break a row.
std::string MarkdownCell(std::string_view s);
// RFC 4648 base64.
std::string Base64(std::string_view bytes);
// A file-name-safe slug: [A-Za-z0-9._-], others become '-'.
std::string Slug(std::string_view s);

}  // namespace grop::reports
