// libmotex: play a .mtex motion texture in-process (no HTTP). The whole public API:
//   motex::api::Texture  open a .mtex, its info, source frames, analyze
//   motex::api::Player   seed or cursor -> frames into your buffer, their terms, transitions
//   motex::api::Error    every failure (ErrorCode says which kind)
// Link with CMake `find_package(motex)` + `motex::motex`, or `pkg-config --cflags --libs motex`.
#pragma once

#include "motex/error.h"
#include "motex/player.h"
#include "motex/texture.h"
#include "motex/version.h"
