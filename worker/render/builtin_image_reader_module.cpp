// The image reader of a binary that links the decoders of decode/ instead of
// loading the OpenImageIO module (tessera-validate): image_reader_module.h.
#include "builtin_image_reader.h"

namespace tessera {

const ImageReaderModule& imageReaderModule() { return builtinImageReader(); }

}  // namespace tessera
