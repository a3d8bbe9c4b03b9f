// motex: build, inspect, synthesize and fetch motion textures. Subcommands live in cmd_*.cpp.
#include <cstdio>
int main() { std::puts("motex: not yet"); return 1; }
