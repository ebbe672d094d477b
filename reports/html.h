// index.html: one self-contained page (no network; plots inlined as SVG data URIs) with every
// table, every plot and the provenance of every run.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "reports/curves.h"
#include "reports/report.h"

namespace grop::reports {

// `svg`: the drawn SVG of each figure by plot name (figures without one are listed as not drawn).
std::string IndexHtml(const Report& r, const std::vector<Figure>& figures,
                      const std::map<std::string, std::string>& svg);

}  // namespace grop::reports
