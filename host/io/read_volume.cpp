// read_volume: the reader chosen by file name; and the box reads of the
// formats that allow them (read_volume_grid, read_volume_part).
#include <clrender/io.hpp>
#include <filesystem>

#include "io/volume_io.hpp"

namespace clrender {
namespace {

enum class Format { Nrrd, Nifti, MetaImage, Dicom };

// The format read_volume reads `path` as; InputError naming the supported
// ones for any other.
Format format_of(const std::string& path) {
  const std::string name = io::lower(std::filesystem::path(path).filename().string());
  auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::char_traits<char>::length(suffix);
    return name.size() >= n && name.compare(name.size() - n, n, suffix) == 0;
  };
  if (ends_with(".nrrd") || ends_with(".nhdr")) return Format::Nrrd;
  if (ends_with(".nii") || ends_with(".nii.gz")) return Format::Nifti;
  if (ends_with(".mhd") || ends_with(".mha")) return Format::MetaImage;
  // A folder is a DICOM series (one named like a file of another format is
  // refused by that format's reader as a folder).
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Format::Dicom;
  if (ends_with(".dcm") || ends_with(".dicom") || ends_with(".ima") || io::looks_like_dicom(path)) {
    return Format::Dicom;
  }
  const char* supported =
      "supported: .nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha, DICOM (a folder, .dcm or a file "
      "starting as DICOM does); raw files need --raw-dims";
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext.empty())
    io::fail(path, std::string("unsupported volume format: no extension (") + supported + ")");
  io::fail(path, "unsupported volume format '" + ext + "' (" + supported + ")");
}

// Where `path`'s voxels lie when a box of them can be read alone; else
// std::nullopt and why not.
std::optional<io::VoxelFile> voxel_file(const std::string& path, Log* log, std::string* why_not) {
  switch (format_of(path)) {
    case Format::Nrrd:
      return io::nrrd_voxel_file(path, log, why_not);
    case Format::Nifti:
      return io::nifti_voxel_file(path, why_not);
    case Format::MetaImage:
      *why_not = "MetaImage";
      return std::nullopt;
    case Format::Dicom:
      *why_not = "DICOM";
      return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

Volume read_volume(const std::string& path, const ReadOptions& options) {
  switch (format_of(path)) {
    case Format::Nrrd:
      return read_nrrd(path, options);
    case Format::Nifti:
      return read_nifti(path, options);
    case Format::MetaImage:
      return read_metaimage(path, options);
    case Format::Dicom:
      return read_dicom(path, options);
  }
  io::fail(path, "unsupported volume format");
}

std::optional<VolumeGrid> read_volume_grid(const std::string& path, const ReadOptions& options) {
  std::string why_not;
  const std::optional<io::VoxelFile> f = voxel_file(path, options.log, &why_not);
  if (!f) return std::nullopt;
  return io::voxel_file_grid(path, *f, options.log);
}

Volume read_volume_part(const std::string& path, VoxelBox box, const ReadOptions& options) {
  std::string why_not;
  const std::optional<io::VoxelFile> f = voxel_file(path, options.log, &why_not);
  if (!f) io::fail(path, "cannot read a box of it alone (" + why_not + "); read the whole volume");
  return io::read_voxel_file_part(path, *f, box, options.log);
}

}  // namespace clrender
