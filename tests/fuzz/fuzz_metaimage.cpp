// MetaImage through clrender's own parser (host/io/metaimage_reader.cpp),
// header and data in one file. The seeds' verdicts are recorded in
// tests/data/metaimage_seed_verdicts.tsv (test_metaimage_verdicts.cpp).
#include <clrender/io.hpp>

#include "fuzz_support.hpp"

CLRENDER_FUZZ_FILE_READER(".mha", clrender::read_volume)
