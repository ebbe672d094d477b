// The report's gallery (`grop report --gallery N`): the paper's Figure 5, qualitative results.
//
// For chosen pairs of each list, one PNG tile: the reference crop with the reference's own axes,
// the query crop with the ground-truth axes, and one query crop per method (the list's leaderboard
// order) with the ground truth and that method's predicted axes, R_query = R_pred R_reference
// (PROTOCOL.md, "The task"), each captioned with the method's name and its angular error on the
// pair. `gallery.html` shows the tiles by category with a legend table per pair; index.html links
// it. docs/gallery.md says how to read it.
//
// - Crops: the runner's (MakeViewInput, view_loader.h): a method's panel at the side its run was
//   given (the run's recorded `crop_size` option, else the runner's default, 256), the reference
//   and ground-truth panels at 256; resized (cv::INTER_AREA, bilinear when enlarging) to the
//   panel side.
// - Axes: the object's x, y, z axes as red, green, blue arrows from its centre, projected with the
//   panel's intrinsics. The centre is the view's translation `t` when the list records it
//   (make-pairs does), turned by the view's in-plane rotation as the image was; otherwise the
//   ray through the box centre (the crop's centre): the drawing is then exact for an object
//   centred there, at any depth. The arrows are 3D segments whose length at the centre's depth is
//   kAxisFraction of the panel, so an axis along the line of sight is foreshortened.
// - Styles: the ground truth as thick dashed arrows, a prediction as thin solid arrows with a dark
//   outline; the reference panel's axes are ground truth. A failure draws what was scored, the
//   identity (eval.h).
// - Selection, per list and per method (leaderboard row): its N best, N median and N worst pairs
//   by its angular error (ties broken by pair id, byte order); then, with two or more methods, the
//   N pairs with the largest spread of the methods' errors (max - min; ties by pair id).
//   A pair in several categories is drawn once.
// - The same inputs give byte-identical tiles (OpenCV's PNG encoder with fixed parameters, no
//   times). The images must be present: a missing one is an IoError naming the file, raised
//   before anything is written.
#pragma once

#include <array>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grop/pair_list.h"
#include "grop/rotation.h"

namespace grop::reports {

struct Report;
struct ListSection;

inline constexpr int kGalleryCropSize = 256;  // the runner's default crop side (CropSizeFor)
inline constexpr double kAxisFraction = 0.3;  // arrow length at the centre's depth / panel side

// One category of a list's gallery.
struct GalleryCategory {
  std::string kind;        // "best", "median", "worst" or "disagreement"
  int run = -1;            // index into Inputs::runs; -1 for "disagreement"
  std::vector<int> pairs;  // indices into the list's pairs, in the category's order
};

struct GalleryTile {
  int pair = -1;     // index into the list's pairs
  std::string file;  // relative to the report folder: gallery/LIST/pINDEX-PAIR.png
  std::string png;   // the encoded tile
  int width = 0, height = 0;
};

struct GallerySection {
  int list = -1;          // index into Inputs::lists
  std::vector<int> runs;  // the list's runs in leaderboard order: the order of the panels
  std::vector<GalleryCategory> categories;
  std::vector<GalleryTile> tiles;  // one per distinct pair of the categories, first seen first
};

// The categories of a section (above). per_category >= 1; fewer pairs where the list has fewer.
std::vector<GalleryCategory> SelectGalleryPairs(const Report& r, const ListSection& s,
                                                int per_category);

// A view as a panel shows it: the runner's crop of side `crop_size` resized to `panel` pixels,
// the panel's intrinsics, and the object's centre in camera coordinates (above: `t`, or a point
// on the ray through the box centre).
struct GalleryCrop {
  cv::Mat image;  // panel x panel, CV_8UC3, RGB
  Mat3 K = Mat3::Identity();
  Vec3 centre = Vec3::UnitZ();
};
GalleryCrop MakeGalleryCrop(const std::filesystem::path& root, const PairView& view, int panel,
                            int crop_size = kGalleryCropSize);
// The centre alone (no image read).
Vec3 ObjectCentre(const PairView& view);

// The projected axes of an object with rotation R (object-to-camera) about `centre`: the origin
// and the tips of x, y, z, in pixel-centre coordinates of the image K projects into.
struct AxisArrows {
  Vec2 origin = Vec2::Zero();
  std::array<Vec2, 3> tips;
  std::array<double, 3> depth{};  // camera z of each tip (the farthest is drawn first)
};
AxisArrows ProjectAxes(const Mat3& R, const Vec3& centre, const Mat3& K, int panel);

enum class AxisStyle { kGroundTruth, kPrediction };
// Draws the arrows on an RGB image (anti-aliased, sub-pixel); line widths scale with `panel`.
void DrawAxes(cv::Mat& rgb, const AxisArrows& a, AxisStyle style, int panel);

// Every section's categories and tiles (Report::options.gallery pairs per category, panels of
// options.gallery_size). Throws IoError naming the image file and the pair when one is missing.
std::vector<GallerySection> BuildGallery(const Report& r);

// gallery.html: the tiles by list and category, with a legend table per pair.
std::string GalleryHtml(const Report& r);

}  // namespace grop::reports
