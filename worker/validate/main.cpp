// tessera-validate scene|probe FILE: the server's upload validator, run in a
// child process under a time and memory limit (server/storage/validator.h).
// The same statistics and refusals as `tessera-worker validate`
// (asset_statistics.h), in a binary without Embree or OpenImageIO, so that
// the server's container image carries neither (docs/farm.md).
#include <exception>

#include "asset_statistics.h"

int main(int argc, char** argv) {
  try {
    return tessera::runValidate(argc, argv, 1, "usage: tessera-validate scene|probe FILE");
  } catch (...) {
    return tessera::reportFailure("tessera-validate");
  }
}
