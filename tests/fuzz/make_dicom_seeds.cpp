// Writes the seeds of tests/fuzz/fuzz_dicom.cpp into a folder (by default
// tests/fuzz/corpus/dicom): small series written by GDCM through
// tests/support/dicom_writer, their files joined with fuzz_dicom's
// separator. Built with the tests (make_dicom_seeds); run it again when
// the seeds should change:
//   ./build/tests/make_dicom_seeds tests/fuzz/corpus/dicom
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>

#include "dicom_writer.hpp"

namespace fs = std::filesystem;
using clrender::test::DicomSeries;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Every file of `dir`, in name order, joined with the separator.
std::string joined(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::string out;
  for (const fs::path& f : files) out += (out.empty() ? "" : "CLRDCM1\n") + slurp(f);
  return out;
}

void seed(const fs::path& out, const std::string& name, const DicomSeries& s, bool multiframe) {
  const fs::path tmp = fs::temp_directory_path() / ("clrender_seed_" + name);
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  if (multiframe) {
    clrender::test::write_dicom_multiframe((tmp / "mf.dcm").string(), s);
  } else {
    clrender::test::write_dicom_series(tmp.string(), s);
  }
  std::ofstream(out / (name + ".dcm"), std::ios::binary) << joined(tmp);
  fs::remove_all(tmp);
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path out = argc > 1 ? argv[1] : "tests/fuzz/corpus/dicom";
  fs::create_directories(out);
  DicomSeries s;
  s.dims = {4, 3, 3};
  seed(out, "ct_uint16_series", s, false);
  DicomSeries hu = s;
  hu.is_signed = true;
  hu.intercept = -1024;
  hu.value = [](int i, int j, int k) { return -500.0 * k + 10 * j + i; };
  hu.row = {0, 1, 0};
  hu.column = {0, 0, -1};
  seed(out, "ct_int16_sagittal_rescaled", hu, false);
  DicomSeries rle = s;
  rle.transfer_syntax = "rle";
  rle.bits = 8;
  seed(out, "mr_uint8_rle", rle, false);
  DicomSeries ls = s;
  ls.transfer_syntax = "jpeg-ls";
  seed(out, "ct_jpeg_ls", ls, false);
  DicomSeries big = s;
  big.transfer_syntax = "big-endian";
  seed(out, "ct_big_endian", big, false);
  DicomSeries mf = s;
  mf.dims = {4, 3, 4};
  seed(out, "enhanced_ct_multiframe", mf, true);
  std::cout << "make_dicom_seeds: seeds in " << out << "\n";
}
