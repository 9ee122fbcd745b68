// Placeholder until the simulator issue: prints its version.
#include <cstdio>
int main() {
  std::printf("icewatch-camsim %s\n", ICEWATCH_VERSION);
  return 0;
}
