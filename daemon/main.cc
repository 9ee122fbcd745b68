// Placeholder until the daemon issue: prints its version.
#include <cstdio>
int main() {
  std::printf("icewatchd %s\n", ICEWATCH_VERSION);
  return 0;
}
