// MOTEX_API marks what libmotex exports. The library is built with -fvisibility=hidden, so
// everything else in it (the engine in core/) stays internal and out of its ABI.
#pragma once

#define MOTEX_API __attribute__((visibility("default")))
