#include "validate_command.h"

#include "validate/asset_statistics.h"

namespace tessera {

int runValidateCommand(int argc, char** argv) {
  return runValidate(argc, argv, 2, "usage: tessera-worker validate scene|probe FILE");
}

}  // namespace tessera
