#pragma once
/// @file
/// Simbody, included the way Debian's libsimbody 3.7 was built. That library is compiled without
/// NDEBUG, and SimTKcommon/internal/StateImpl.h gives CacheEntryInfo other members under
/// `#ifndef NDEBUG`: code that sees the header with NDEBUG defined inlines State functions
/// (updQ(), updU(), ...) against another layout than the library's and corrupts memory. Every
/// file that includes Simbody includes it through here, and is compiled with -UNDEBUG
/// (gridwalk_simbody_sources() in cmake/GridwalkTargets.cmake).

#ifdef NDEBUG
#error \
    "Simbody's headers must be compiled without NDEBUG, as Debian's libsimbody was: add this file to gridwalk_simbody_sources() (-UNDEBUG)"
#endif

#include <Simbody.h>
