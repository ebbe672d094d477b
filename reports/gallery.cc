#include "reports/gallery.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <tuple>

#include "grop/error.h"
#include "grop/method.h"
#include "grop/view_loader.h"
#include "reports/plots.h"
#include "reports/report.h"
#include "reports/text.h"

namespace grop::reports {

namespace {

constexpr int kShift = 4;  // sub-pixel bits of the drawing calls
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// RGB: the object's x, y, z axes.
const cv::Scalar kAxisColour[3] = {{235, 35, 35}, {20, 185, 20}, {40, 90, 255}};
const cv::Scalar kOutline(25, 25, 25);
const cv::Scalar kInk(20, 20, 20);
const cv::Scalar kPaper(255, 255, 255);
const cv::Scalar kNeutralBar(150, 150, 150);

cv::Point Fixed16(const Vec2& p) {
  return {static_cast<int>(std::lround(p.x() * (1 << kShift))),
          static_cast<int>(std::lround(p.y() * (1 << kShift)))};
}

cv::Scalar HexRgb(const std::string& hex) {  // "#rrggbb"
  const unsigned long v = std::stoul(hex.substr(1), nullptr, 16);
  return cv::Scalar(double((v >> 16) & 0xff), double((v >> 8) & 0xff), double(v & 0xff));
}

int ColourIndex(const Report& r, const std::string& key) {
  const auto it = std::lower_bound(r.method_keys.begin(), r.method_keys.end(), key);
  return static_cast<int>(it - r.method_keys.begin());
}

// Panel-relative sizes: 1 at a 128-pixel panel.
double Unit(int panel) {
  return panel / 128.0;
}

void Segment(cv::Mat& img, const Vec2& a, const Vec2& b, const cv::Scalar& c, int thickness) {
  cv::line(img, Fixed16(a), Fixed16(b), c, thickness, cv::LINE_AA, kShift);
}

// The two strokes (or, filled, the triangle) of an arrow head at `tip` pointing along `dir`.
std::array<Vec2, 3> Head(const Vec2& tip, const Vec2& dir, double len) {
  const double a = RadFromDeg(25);
  const Vec2 back = -dir;
  const Vec2 l(std::cos(a) * back.x() - std::sin(a) * back.y(),
               std::sin(a) * back.x() + std::cos(a) * back.y());
  const Vec2 r(std::cos(a) * back.x() + std::sin(a) * back.y(),
               -std::sin(a) * back.x() + std::cos(a) * back.y());
  return {tip, tip + len * l, tip + len * r};
}

void Arrow(cv::Mat& img, const Vec2& from, const Vec2& to, const cv::Scalar& colour,
           AxisStyle style, double unit) {
  // A centre far outside the panel (a foreign list's odd t) draws nothing, and overflows nothing.
  const double far = 1e6;
  if (!(from.cwiseAbs().maxCoeff() < far && to.cwiseAbs().maxCoeff() < far)) return;
  const Vec2 d = to - from;
  const double len = d.norm();
  if (!(len >= 0.5)) return;  // an axis along the line of sight: nothing to draw
  const Vec2 dir = d / len;
  const double head = std::min(0.35 * len, 7.0 * unit);
  const auto h = Head(to, dir, head);
  if (style == AxisStyle::kGroundTruth) {
    const int t = std::max(2, static_cast<int>(std::lround(3 * unit)));
    const double dash = 5 * unit, gap = 3 * unit, shaft = len - 0.8 * head;
    for (double s = 0; s < shaft; s += dash + gap)
      Segment(img, from + s * dir, from + std::min(s + dash, shaft) * dir, colour, t);
    std::vector<cv::Point> tri = {Fixed16(h[0]), Fixed16(h[1]), Fixed16(h[2])};
    cv::fillConvexPoly(img, tri, colour, cv::LINE_AA, kShift);
  } else {
    const int t = std::max(1, static_cast<int>(std::lround(1.25 * unit)));
    for (int pass = 0; pass < 2; ++pass) {  // a dark outline, then the colour
      const cv::Scalar& c = pass == 0 ? kOutline : colour;
      const int w = pass == 0 ? t + 2 : t;
      Segment(img, from, to, c, w);
      Segment(img, h[0], h[1], c, w);
      Segment(img, h[0], h[2], c, w);
    }
  }
}

double FontScale(int panel) {
  return 0.3 + 0.2 * Unit(panel);
}

int LineHeight(int panel) {
  int base = 0;
  const cv::Size s = cv::getTextSize("Hg", kFont, FontScale(panel), 1, &base);
  return s.height + base + static_cast<int>(std::lround(4 * Unit(panel)));
}

// The text, shortened with ".." until it fits `width` pixels.
std::string Fit(std::string text, int width, int panel) {
  int base = 0;
  auto w = [&](const std::string& t) {
    return cv::getTextSize(t, kFont, FontScale(panel), 1, &base).width;
  };
  if (w(text) <= width) return text;
  while (!text.empty() && w(text + "..") > width) text.pop_back();
  return text + "..";
}

void Text(cv::Mat& img, const std::string& text, int x, int y_top, int width, int panel) {
  int base = 0;
  const cv::Size s = cv::getTextSize("Hg", kFont, FontScale(panel), 1, &base);
  cv::putText(img, Fit(text, width, panel), {x, y_top + s.height + 1}, kFont, FontScale(panel),
              kInk, 1, cv::LINE_AA);
}

struct PanelSpec {
  const GalleryCrop* crop = nullptr;
  const Mat3* gt = nullptr;    // drawn as ground truth
  const Mat3* pred = nullptr;  // drawn as a prediction
  cv::Scalar bar = kNeutralBar;
  std::string line1, line2;
};

std::string ErrorText(const PairOutcome& o) {
  std::string t = Fixed(o.err_deg, 1) + " deg";
  if (o.failure) t += " (fail)";
  if (o.fallback) t += " (fb)";
  return t;
}

// The crop side a run's method was given: its recorded `crop_size` option (the built-in baselines'
// crop_size_option), else the runner's default.
int RunCropSize(const Run& run) {
  auto it = run.options.find("crop_size");
  if (it != run.options.end() && it->is_number_integer()) {
    const int64_t v = it->get<int64_t>();
    if (v >= 8 && v <= 8192) return static_cast<int>(v);
  }
  return kGalleryCropSize;
}

// The files LoadViewImage reads, checked first: OpenCV's imread would also log a warning of its
// own about a missing file, a second line beside the error.
void RequireFiles(const std::filesystem::path& root, const PairView& view) {
  auto check = [&](const std::string& rel, const char* what) {
    const std::filesystem::path p(rel);
    const std::filesystem::path file = p.is_absolute() ? p : root / p;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) throw IoError(Printable(file.string()) + what);
  };
  check(view.image, ": missing or not a readable image");
  auto bg = view.extra.find("background");
  if (bg != view.extra.end() && bg->is_object() && bg->contains("image") &&
      (*bg)["image"].is_string())
    check((*bg)["image"].get<std::string>(), ": cannot read background image");
}

GalleryTile DrawTile(const Report& r, const GallerySection& sec, int pair_index, int panel) {
  const PairList& list = r.inputs.lists[sec.list];
  const Pair& p = list.pairs[pair_index];
  const std::filesystem::path root = DatasetRoot(list);
  // The query crop at each crop side a run used (most: the runner's default), made once.
  std::map<int, GalleryCrop> query;
  GalleryCrop ref;
  auto crop = [&](const PairView& view, const char* role, int side) {
    try {
      RequireFiles(root, view);
      return MakeGalleryCrop(root, view, panel, side);
    } catch (const IoError& e) {
      throw IoError("gallery of " + Quoted(list.name) + ", pair " + Quoted(p.id) + ", " + role +
                    " view: " + e.what() + " (the gallery draws the list's images; dataset root " +
                    Printable(root.string()) + ")");
    }
  };
  ref = crop(p.reference, "reference", kGalleryCropSize);
  query[kGalleryCropSize] = crop(p.query, "query", kGalleryCropSize);
  std::vector<PanelSpec> panels;
  panels.push_back({&ref, &p.reference.R, nullptr, kNeutralBar, "reference", "its own axes"});
  panels.push_back(
      {&query[kGalleryCropSize], &p.query.R, nullptr, kNeutralBar, "query", "ground truth"});
  std::vector<Mat3> predicted;  // R_pred R_reference, one per run
  predicted.reserve(sec.runs.size());
  for (int run : sec.runs) {
    const Run& rn = r.inputs.runs[run];
    const PairOutcome& o = rn.eval.outcomes[pair_index];
    const int side = RunCropSize(rn);
    if (!query.count(side)) query[side] = crop(p.query, "query", side);
    predicted.push_back(o.R_scored * p.reference.R);
    panels.push_back({&query[side], &p.query.R, &predicted.back(),
                      HexRgb(MethodColour(ColourIndex(r, rn.key))), rn.label, ErrorText(o)});
  }

  const double unit = Unit(panel);
  const int gap = std::max(2, static_cast<int>(std::lround(4 * unit)));
  const int bar = std::max(2, static_cast<int>(std::lround(3 * unit)));
  const int line = LineHeight(panel);
  const int n = static_cast<int>(panels.size());
  const int width = n * panel + (n + 1) * gap;
  const int header = line + gap;
  const int height = header + panel + bar + 2 * line + gap;
  cv::Mat tile(height, width, CV_8UC3, kPaper);
  Text(tile, p.id + "   object " + p.object + "   ground truth " + Fixed(p.angle_deg, 1) + " deg",
       gap, gap / 2, width - 2 * gap, panel);
  for (int k = 0; k < n; ++k) {
    const PanelSpec& ps = panels[k];
    const int x = gap + k * (panel + gap);
    cv::Mat img = ps.crop->image.clone();
    if (ps.gt)
      DrawAxes(img, ProjectAxes(*ps.gt, ps.crop->centre, ps.crop->K, panel),
               AxisStyle::kGroundTruth, panel);
    if (ps.pred)
      DrawAxes(img, ProjectAxes(*ps.pred, ps.crop->centre, ps.crop->K, panel),
               AxisStyle::kPrediction, panel);
    img.copyTo(tile(cv::Rect(x, header, panel, panel)));
    tile(cv::Rect(x, header + panel, panel, bar)).setTo(ps.bar);
    Text(tile, ps.line1, x + 1, header + panel + bar, panel - 2, panel);
    Text(tile, ps.line2, x + 1, header + panel + bar + line, panel - 2, panel);
  }

  GalleryTile t;
  t.pair = pair_index;
  t.file =
      "gallery/" + Slug(list.name) + "/p" + std::to_string(pair_index) + "-" + Slug(p.id) + ".png";
  t.width = width;
  t.height = height;
  cv::Mat bgr;
  cv::cvtColor(tile, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> buf;
  if (!cv::imencode(".png", bgr, buf,
                    {cv::IMWRITE_PNG_COMPRESSION, 9, cv::IMWRITE_PNG_STRATEGY,
                     cv::IMWRITE_PNG_STRATEGY_DEFAULT}))
    throw IoError(t.file + ": the PNG encoder failed");
  t.png.assign(buf.begin(), buf.end());
  return t;
}

// Pair indices sorted by `key` (ascending), ties by pair id.
std::vector<int> SortedBy(const PairList& list, const std::vector<double>& key) {
  std::vector<int> idx(list.pairs.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    if (key[a] != key[b]) return key[a] < key[b];
    return list.pairs[a].id < list.pairs[b].id;
  });
  return idx;
}

const char* CategoryTitle(const std::string& kind) {
  if (kind == "best") return "Best pairs of ";
  if (kind == "median") return "Median pairs of ";
  if (kind == "worst") return "Worst pairs of ";
  return "";
}

}  // namespace

std::vector<GalleryCategory> SelectGalleryPairs(const Report& r, const ListSection& s,
                                                int per_category) {
  const PairList& list = r.inputs.lists[s.list];
  const int np = static_cast<int>(list.pairs.size());
  const int k = std::min(per_category, np);
  std::vector<GalleryCategory> cats;
  if (k < 1 || s.rows.empty()) return cats;
  std::vector<double> lo(np, INFINITY), hi(np, -INFINITY);
  for (const LeaderboardRow& row : s.rows) {
    const auto& outs = r.inputs.runs[row.run].eval.outcomes;
    std::vector<double> err(np);
    for (int i = 0; i < np; ++i) {
      err[i] = outs[i].err_deg;
      lo[i] = std::min(lo[i], err[i]);
      hi[i] = std::max(hi[i], err[i]);
    }
    const std::vector<int> order = SortedBy(list, err);
    const int mid = (np - k) / 2;
    cats.push_back({"best", row.run, {order.begin(), order.begin() + k}});
    cats.push_back({"median", row.run, {order.begin() + mid, order.begin() + mid + k}});
    for (double& e : err) e = -e;  // the largest errors first, ties still by ascending id
    const std::vector<int> worst = SortedBy(list, err);
    cats.push_back({"worst", row.run, {worst.begin(), worst.begin() + k}});
  }
  if (s.rows.size() >= 2) {
    std::vector<double> neg_spread(np);
    for (int i = 0; i < np; ++i) neg_spread[i] = -(hi[i] - lo[i]);
    const std::vector<int> order = SortedBy(list, neg_spread);
    cats.push_back({"disagreement", -1, {order.begin(), order.begin() + k}});
  }
  return cats;
}

Vec3 ObjectCentre(const PairView& view) {
  auto it = view.extra.find("t");
  if (it != view.extra.end() && it->is_array() && it->size() == 3 &&
      std::all_of(it->begin(), it->end(), [](const Json& v) { return v.is_number(); })) {
    const Vec3 t((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>());
    // make-pairs records the view's translation before the in-plane turn it applies to the image
    // and to R (pairs/protocols.cc): turn it the same way.
    if (t.allFinite() && t.z() > 0) return RotZ(RadFromDeg(view.inplane_deg)) * t;
  }
  const Vec3 ray = view.K.inverse() * Vec3(view.bbox.cx() - 0.5, view.bbox.cy() - 0.5, 1.0);
  return ray / ray.z();
}

GalleryCrop MakeGalleryCrop(const std::filesystem::path& root, const PairView& view, int panel,
                            int crop_size) {
  const ViewInput in = MakeViewInput(root, view, crop_size, false);
  GalleryCrop g;
  g.centre = ObjectCentre(view);
  if (panel == crop_size) {
    g.image = in.crop;
    g.K = in.K_crop;
    return g;
  }
  const double f = double(panel) / crop_size;
  cv::resize(in.crop, g.image, cv::Size(panel, panel), 0, 0,
             f < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  // cv::resize maps pixel centres as x_out = f (x_in + 0.5) - 0.5.
  Mat3 b = Mat3::Identity();
  b(0, 0) = b(1, 1) = f;
  b(0, 2) = b(1, 2) = 0.5 * f - 0.5;
  g.K = b * in.K_crop;
  return g;
}

AxisArrows ProjectAxes(const Mat3& R, const Vec3& centre, const Mat3& K, int panel) {
  // A 3D length that spans kAxisFraction of the panel at the centre's depth.
  const double len = kAxisFraction * panel * centre.z() / K(0, 0);
  auto project = [&](const Vec3& x) {
    const Vec3 p = K * x;
    return Vec2(p.x() / p.z(), p.y() / p.z());
  };
  AxisArrows a;
  a.origin = project(centre);
  for (int k = 0; k < 3; ++k) {
    Vec3 tip = centre + len * R.col(k);
    tip.z() = std::max(tip.z(), 0.05 * centre.z());  // never behind the camera
    a.tips[k] = project(tip);
    a.depth[k] = tip.z();
  }
  return a;
}

void DrawAxes(cv::Mat& rgb, const AxisArrows& a, AxisStyle style, int panel) {
  std::array<int, 3> order = {0, 1, 2};  // the farthest first, so nearer axes lie on top
  std::stable_sort(order.begin(), order.end(),
                   [&](int i, int j) { return a.depth[i] > a.depth[j]; });
  for (int k : order) Arrow(rgb, a.origin, a.tips[k], kAxisColour[k], style, Unit(panel));
}

std::vector<GallerySection> BuildGallery(const Report& r) {
  std::vector<GallerySection> out;
  if (r.options.gallery < 1) return out;
  for (const ListSection& s : r.sections) {
    if (s.rows.empty()) continue;
    GallerySection g;
    g.list = s.list;
    for (const LeaderboardRow& row : s.rows) g.runs.push_back(row.run);
    g.categories = SelectGalleryPairs(r, s, r.options.gallery);
    std::vector<bool> seen(r.inputs.lists[s.list].pairs.size(), false);
    for (const GalleryCategory& c : g.categories)
      for (int i : c.pairs) {
        if (seen[i]) continue;
        seen[i] = true;
        g.tiles.push_back(DrawTile(r, g, i, r.options.gallery_size));
      }
    out.push_back(std::move(g));
  }
  return out;
}

std::string GalleryHtml(const Report& r) {
  const Inputs& in = r.inputs;
  auto H = [](const std::string& s) { return HtmlEscape(s); };
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>GROP gallery</title>\n<style>\n"
    << "body { font-family: sans-serif; margin: 2em; color: #222; }\n"
    << "figure { margin: 0.8em 0 2em; }\n"
    << "div.tile { overflow-x: auto; }\n"
    << "table { border-collapse: collapse; font-size: 0.85em; margin-top: 0.4em; }\n"
    << "th, td { padding: 0.15em 0.6em; border-bottom: 1px solid #ddd; text-align: right; }\n"
    << "td.name, th.name { text-align: left; }\n"
    << "span.swatch { display: inline-block; width: 1.4em; height: 0.8em; "
       "vertical-align: middle; }\n"
    << "p.note { color: #555; font-size: 0.9em; max-width: 60em; }\n"
    << "</style>\n</head>\n<body>\n<h1>GROP gallery</h1>\n<p class=\"note\">Qualitative "
       "results, as the paper's Figure 5: per pair, the reference crop with its own axes, the "
       "query crop with the ground-truth axes, then one query crop per method (leaderboard "
       "order) with the ground truth and the method's prediction, R_query = R_pred "
       "R_reference. The object's x, y, z axes are red, green and blue arrows from its centre; "
       "the ground truth is drawn thick and dashed, a prediction thin and solid with a dark "
       "outline; the bar under a method's panel is its colour in the report's plots. Errors "
       "are angular errors in degrees, marked (fb) for a fallback and (fail) for a failure, "
       "which is drawn as it was scored: the identity. The crops are the runner's, each method's "
       "panel the crop its run was given (its crop_size "
       "option, else the runner's "
    << kGalleryCropSize << " pixels), shown at " << r.options.gallery_size
    << " pixels. Pairs: each method's " << r.options.gallery
    << " best, median and worst by its error (ties by pair id), and the " << r.options.gallery
    << (r.options.gallery == 1 ? " pair" : " pairs")
    << " with the largest spread of the methods' errors (with two methods or more).</p>\n"
    << "<nav><ul>\n";
  for (const GallerySection& g : r.gallery)
    o << "<li><a href=\"#gallery-" << H(Slug(in.lists[g.list].name)) << "\">"
      << H(in.lists[g.list].name) << "</a> (" << g.tiles.size() << " pairs)</li>\n";
  o << "</ul></nav>\n";
  for (const GallerySection& g : r.gallery) {
    const PairList& list = in.lists[g.list];
    const std::string slug = Slug(list.name);
    std::vector<const GalleryTile*> tile_of(list.pairs.size(), nullptr);
    for (const GalleryTile& t : g.tiles) tile_of[t.pair] = &t;
    o << "<section id=\"gallery-" << H(slug) << "\">\n<h2>" << H(list.name) << "</h2>\n";
    for (size_t c = 0; c < g.categories.size(); ++c) {
      const GalleryCategory& cat = g.categories[c];
      o << "<h3 id=\"gallery-" << H(slug) << "-" << c << "\">";
      if (cat.run >= 0)
        o << CategoryTitle(cat.kind) << H(in.runs[cat.run].label);
      else
        o << "Pairs on which the methods disagree most (largest spread of their errors)";
      o << "</h3>\n";
      for (int i : cat.pairs) {
        const GalleryTile& t = *tile_of[i];
        const Pair& p = list.pairs[i];
        o << "<figure>\n<div class=\"tile\"><img src=\"" << H(t.file) << "\" width=\"" << t.width
          << "\" height=\"" << t.height << "\" alt=\"" << H(p.id) << "\"></div>\n<figcaption>"
          << "Pair <code>" << H(p.id) << "</code>, object " << H(p.object)
          << ", ground-truth rotation " << Fixed(p.angle_deg, 1) << " deg.\n"
          << "<table class=\"legend\">\n<tr><th class=\"name\">Method</th><th>Error (deg)</th>"
          << "<th class=\"name\">Status</th></tr>\n";
        for (int run : g.runs) {
          const Run& rn = in.runs[run];
          const PairOutcome& out = rn.eval.outcomes[i];
          o << "<tr><td class=\"name\"><span class=\"swatch\" style=\"background:"
            << MethodColour(ColourIndex(r, rn.key)) << "\"></span> " << H(rn.label) << "</td><td>"
            << Fixed(out.err_deg, 1) << "</td><td class=\"name\">"
            << (out.failure    ? "failure: " + H(out.problem)
                : out.fallback ? "fallback"
                               : "ok")
            << "</td></tr>\n";
        }
        o << "</table></figcaption>\n</figure>\n";
      }
    }
    o << "</section>\n";
  }
  // Counts the tiles that decoded; headless checks read the body's data attributes.
  o << "<script>\nwindow.addEventListener('load', function () {\n"
    << "  var imgs = document.images, ok = 0;\n"
    << "  for (var i = 0; i < imgs.length; ++i) if (imgs[i].complete && imgs[i].naturalWidth > 0) "
       "++ok;\n"
    << "  document.body.setAttribute('data-images-total', imgs.length);\n"
    << "  document.body.setAttribute('data-images-loaded', ok);\n});\n</script>\n"
    << "</body>\n</html>\n";
  return o.str();
}

}  // namespace grop::reports
