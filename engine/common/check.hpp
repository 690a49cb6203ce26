#pragma once
// ASR_REQUIRE: a precondition a caller can violate -> asr::InvalidArgument (each has a test).
// ASR_ASSERT: an internal invariant -> std::logic_error (a bug if it ever fires).
#include <stdexcept>
#include <string>

#include "engine/common/error.hpp"

#define ASR_REQUIRE(cond, pointer, msg)                          \
  do {                                                           \
    if (!(cond)) throw ::asr::InvalidArgument((pointer), (msg)); \
  } while (0)

#define ASR_ASSERT(cond, msg)                                                                \
  do {                                                                                       \
    if (!(cond))                                                                             \
      throw std::logic_error(std::string("invariant violated: ") + (msg) + " at " __FILE__); \
  } while (0)
