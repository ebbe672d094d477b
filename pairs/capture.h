// The capture protocol: a folder of posed photos of one static object (a phone capture through
// COLMAP, or a NeRF-style transforms.json) as a pair list. docs/captures.md is the user's guide;
// this is the contract.
//
// What is read (capture_formats.h for the files):
// - the model: `--model` when given (a COLMAP model folder or a transforms.json, relative to the
//   root or absolute), else the first of ROOT/transforms.json, ROOT/sparse/0/, ROOT/sparse/,
//   ROOT/colmap/sparse/0/, ROOT/ that holds one (a COLMAP folder: cameras.bin + images.bin, else
//   cameras.txt + images.txt).
// - the images: COLMAP names are relative to ROOT/images/ when that folder exists, else to ROOT;
//   transforms.json's file_path to the file's folder (a path without an extension that does not
//   exist gets .png, then .jpg, as instant-ngp does). Read as they are (no EXIF rotation, as the
//   runner reads them), and their size must be the camera's.
// - masks, for the box (non-zero = object): transforms.json's per-frame mask_path, or for COLMAP
//   ROOT/masks/NAME.png (COLMAP's own convention) or ROOT/masks/NAME-with-.png-for-its-extension;
//   with masks, every frame needs one.
//
// The object's box in a view comes from a region, in this order of precedence: options.box (a
// world-axis box: its 8 corners projected), options.center (a sphere, radius options.radius or
// the default below), the masks (their bounding box after undistortion), else the default sphere:
// centred on the point nearest all the cameras' optical axes (least squares), with the radius
// whose outline spans half the smaller image side in the median view (camera distance d, half
// field of view a of the smaller side: r = d sin(atan(tan(a) / 2)), the median over views).
// A sphere's outline is projected exactly (the dual conic's tangent lines). A view whose region
// box has less than options.min_inside of its area inside the image, or whose region reaches
// behind the camera, or whose mask is empty, is skipped; the list's protocol record counts and
// names them.
//
// Undistortion: a camera with distortion has its images undistorted (OpenCV's
// initUndistortRectifyMap + remap, bilinear; masks nearest) onto a pinhole camera with the same K
// and size, written as PNG to CACHE/undistorted/NAME (CACHE: options.cache, default ROOT/grop;
// NAME the frame's name with ".png" appended unless it ends so, ".." components as "__" and no
// root, so that nothing is written outside CACHE), with CACHE/undistorted.json recording for each
// the source's and the output's SHA-256 and the camera; a rerun reuses an output whose record
// matches (same source bytes, same camera, output unchanged) and rewrites the others. Pinhole
// frames keep their original files. The list's view paths are relative to the dataset root, ROOT
// (undistorted: "grop/undistorted/NAME"), and such a view's `source_image` names its photo. Every
// file is written atomically, and only after everything was read and checked: bad input writes
// nothing.
//
// The pairs: every ordered pair of two different usable views whose rotations are less than
// options.max_angle_deg apart (full rotations: a capture has no in-plane policy), at most
// options.max_pairs of them drawn by the seed (all when there are fewer, unless options.exact),
// the shared rules of protocols.h (PairsBelowAngle, DrawIndices, MakePairView, JitterPair). Each
// view's R is its camera's world-to-camera rotation (the world is static with the object), so
// R_gt = R_query R_reference^T. One object, named after the root folder; pooled averaging.
#pragma once

#include <array>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "grop/pair_list.h"
#include "pairs/capture_formats.h"
#include "pairs/protocols.h"

namespace grop::pairs {

struct CaptureOptions {
  std::filesystem::path root;   // the capture folder
  std::filesystem::path model;  // "" : found under root (above)
  std::filesystem::path cache;  // "" : root/grop
  // The region (world units of the model); see the header comment for the precedence.
  std::optional<Vec3> center;
  double radius = 0;                         // sphere radius; 0: the default from the views
  std::optional<std::array<double, 6>> box;  // x0, y0, z0, x1, y1, z1 (min corner, max corner)
  bool use_masks = true;                     // false: ignore the capture's masks
  double min_inside = 0.5;  // a view is skipped when less of its region box is in the image
  uint64_t seed = kDefaultSeed;
  double max_angle_deg = 90.0;
  int max_pairs = 1000;  // at most this many pairs, drawn by the seed
  bool exact = false;    // max_pairs must be met (an error otherwise)
  double jitter = 0.0;
  int crop_size = 256;
  std::string name;    // default "capture-<root folder name>"
  std::string object;  // default: the root folder's name
  void Check() const;  // throws UsageError
};

// Reads the capture, writes the undistorted images (when there are any) and returns the list.
// FormatError names the model file and the frame for a malformed capture; UsageError for bad
// options (a region given by the options that projects into no view included).
PairList MakeCapturePairs(const CaptureOptions& options);

// The model file(s) MakeCapturePairs reads for `options` (a folder for COLMAP, a file for
// transforms.json), and the model parsed from them.
struct LoadedCaptureModel {
  std::filesystem::path path;  // the COLMAP folder or the transforms.json
  std::filesystem::path file;  // the file frames' errors name (images.*, transforms.json)
  CaptureModel model;
};
LoadedCaptureModel LoadCaptureModel(const std::filesystem::path& root,
                                    const std::filesystem::path& model = {});

// A distorted image undistorted onto the pinhole camera with the same K and size (the same call
// MakeCapturePairs makes). `interpolation`: cv::INTER_LINEAR for images, INTER_NEAREST for masks.
cv::Mat UndistortImage(const cv::Mat& image, const CaptureCamera& camera, int interpolation);

// The point nearest (least squares) to the optical axes of cameras with these world-to-camera
// rotations and centres; throws FormatError(file, "", ...) when the axes are nearly parallel.
Vec3 NearestPointToAxes(const std::vector<Mat3>& R, const std::vector<Vec3>& centers,
                        const std::string& file);

// The bounding box (edge coordinates, grop/crop.h) of a sphere's outline in a pinhole view
// (K, world-to-camera R, centre C), or nullopt when the sphere reaches behind the camera plane.
std::optional<Box> ProjectSphere(const Mat3& K, const Mat3& R, const Vec3& C, const Vec3& center,
                                 double radius);

}  // namespace grop::pairs
