// NIfTI-1 and NIfTI-2 through niftilib (host/io/nifti_reader.cpp), uncompressed single files.
#include <clrender/io.hpp>

#include "fuzz_support.hpp"

CLRENDER_FUZZ_FILE_READER(".nii", clrender::read_volume)
