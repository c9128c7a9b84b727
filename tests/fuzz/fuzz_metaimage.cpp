// MetaImage through ITK's MetaIO (host/io/metaimage_reader.cpp), header and data in one file.
#include <clrender/io.hpp>

#include "fuzz_support.hpp"

CLRENDER_FUZZ_FILE_READER(".mha", clrender::read_volume)
