#pragma once
// NIfTI test files written through niftilib (nifti2_io, which writes both
// NIfTI versions), for the tests of the NIfTI reader and of box reads.
#include <gtest/gtest.h>
#include <nifti2_io.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "volume_test_util.hpp"

namespace clrender::test {

struct NiftiFree {
  void operator()(nifti_image* n) const { nifti_image_free(n); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiFree>;

// A single-file NIfTI-1 (version 1), written by niftilib, or NIfTI-2
// (version 2): the header is niftilib's own conversion of the image
// (nifti_convert_nim2n2hdr), written here with the full signature and the
// data after it, since niftilib 3.0 writes NIfTI-2 only for images that do
// not fit NIfTI-1. A ".gz" name is gzipped through zlib. `swapped`: a
// NIfTI-2 in the byte order the host does not have.
inline void write_nifti(nifti_image* n, const std::string& path, int version = 1,
                        bool swapped = false) {
  if (version == 1) {
    ASSERT_EQ(nifti_set_filenames(n, path.c_str(), 0, 1), 0);
    nifti_image_write(n);
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    return;
  }
  nifti_2_header h;
  n->nifti_type = NIFTI_FTYPE_NIFTI2_1;
  n->iname_offset = 544;  // the header, then 4 bytes: no extensions
  ASSERT_EQ(nifti_convert_nim2n2hdr(n, &h), 0);
  n->nifti_type = NIFTI_FTYPE_NIFTI1_1;
  ASSERT_EQ(h.sizeof_hdr, 540);
  ASSERT_EQ(h.vox_offset, 544);
  std::memcpy(h.magic, "n+2\0\r\n\032\n", 8);
  std::string data(static_cast<const char*>(n->data),
                   std::size_t(n->nvox) * std::size_t(n->nbyper));
  if (swapped) {
    // The other byte order than the host's, header and data alike.
    nifti_swap_as_nifti2(&h);
    if (n->swapsize > 1) nifti_swap_Nbytes(n->nvox, n->swapsize, data.data());
  }
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += std::string(4, '\0');
  bytes += data;
  if (path.size() > 3 && path.substr(path.size() - 3) == ".gz") {
    gzFile f = gzopen(path.c_str(), "wb");
    ASSERT_TRUE(f) << path;
    ASSERT_EQ(gzwrite(f, bytes.data(), unsigned(bytes.size())), int(bytes.size()));
    ASSERT_EQ(gzclose(f), Z_OK);
  } else {
    write_file(path, bytes);
  }
}

// A qform of 180 degrees about z (b = c = 0, d = 1): x and y flip; qfac -1
// flips z too; offset (10, 20, 30).
inline void set_flipping_qform(nifti_image* n) {
  n->qform_code = NIFTI_XFORM_SCANNER_ANAT;
  n->quatern_b = 0.f;
  n->quatern_c = 0.f;
  n->quatern_d = 1.f;
  n->qfac = -1.f;
  n->qoffset_x = 10.f;
  n->qoffset_y = 20.f;
  n->qoffset_z = 30.f;
}

}  // namespace clrender::test
