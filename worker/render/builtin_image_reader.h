#pragma once
// tessera-validate's image reader: the decoders of decode/, picked by the
// file's magic bytes (image_magic.h), behind the same ImageReaderModule
// interface as the worker's OpenImageIO module, so that both readers are
// called, and can be compared, the same way.
#include "image_reader_module.h"

namespace tessera {

const ImageReaderModule& builtinImageReader();

}  // namespace tessera
