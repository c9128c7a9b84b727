// NRRD through teem (host/io/nrrd_reader.cpp): attached headers with raw,
// gzip, ascii or hex data; a detached header may name data files beside it.
#include <clrender/io.hpp>

#include "fuzz_support.hpp"

CLRENDER_FUZZ_FILE_READER(".nrrd", clrender::read_volume)
