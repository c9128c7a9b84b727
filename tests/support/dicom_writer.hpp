#pragma once
// DICOM test data written through GDCM's writer (the library the reader
// uses, but its writing half): a volume of known stored values as a series
// of single-frame files, or as one multi-frame (enhanced) file, with any
// orientation, spacing, rescale, sign and transfer syntax.
#include <array>
#include <functional>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

namespace clrender::test {

struct DicomSeries {
  glm::ivec3 dims{5, 4, 6};  ///< columns, rows, slices
  /// Stored value of voxel (i: column, j: row, k: slice in position order).
  std::function<double(int, int, int)> value = [](int i, int j, int k) {
    return i + 10 * j + 100 * k;
  };
  int bits = 16;  ///< 8 or 16 bits allocated (and stored)
  bool is_signed = false;
  std::array<double, 3> row{1, 0, 0};     ///< direction of a row (i grows), LPS
  std::array<double, 3> column{0, 1, 0};  ///< direction of a column (j grows)
  double row_spacing = 0.5;               ///< PixelSpacing[0]: between rows (along column)
  double column_spacing = 0.75;           ///< PixelSpacing[1]: between columns (along row)
  double slice_spacing = 2.0;             ///< along row x column
  std::array<double, 3> origin{-10, 20, 30};
  /// Slice k's distance from `origin` along the normal; empty: k * slice_spacing.
  std::vector<double> offsets;
  /// Slice k is also moved k times this sideways (a gantry tilt).
  std::array<double, 3> shear{0, 0, 0};
  double slope = 1.0, intercept = 0.0;
  std::string modality = "CT";
  std::string series_uid = "1.2.826.0.1.3680043.2.1143.7.1";
  std::string description = "test series";
  std::string name_prefix = "IM";  ///< file names start with it
  /// "" (explicit VR little endian), "implicit", "big-endian", "rle",
  /// "jpeg-lossless", "jpeg-ls", "jpeg2000".
  std::string transfer_syntax;
};

/// Writes one file per slice into `dir`, named so that name order is not
/// position order (a fixed shuffle), and returns the names in slice order.
/// `skip` leaves those slices out (a gap).
std::vector<std::string> write_dicom_series(const std::string& dir, const DicomSeries& s,
                                            const std::vector<int>& skip = {});

/// One enhanced (multi-frame) CT or MR file holding every slice, the frames
/// stored in reverse position order, positions per frame.
void write_dicom_multiframe(const std::string& path, const DicomSeries& s);

/// A DICOM object without pixels (a Basic Text SR) in the same series.
void write_dicom_report(const std::string& path, const std::string& series_uid);

/// Rewrites a DICOM file's ImagePositionPatient and SOPInstanceUID, keeping
/// everything else (the pixel data bytes, compressed or not, and the
/// transfer syntax) as it is.
void rewrite_dicom_position(const std::string& in, const std::string& out,
                            const std::array<double, 3>& position, const std::string& sop_uid);

}  // namespace clrender::test
