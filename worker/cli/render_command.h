#pragma once
// `tessera-worker render SCENE ... -o OUT.(exr|png)`: the offline renderer,
// on the same tile/pass code path as the service (CONTRACT "Binaries").
namespace tessera {
int runRenderCommand(int argc, char** argv);  // argv[1] == "render"
void printRenderUsage();
}  // namespace tessera
