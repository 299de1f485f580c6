// fastddsgen 2.3's mao.cxx, compiled with mao::msg's names in scope:
// fastddsgen 2.3 writes the IDL constants used as array bounds
// (kMaxRadiators, ...) unqualified in member definitions outside the
// namespace, which does not compile on its own (a fastddsgen bug; the IDL
// is valid, and later fastddsgen versions qualify them).
#include "mao.h"
using namespace mao::msg;  // NOLINT: see above
#include "mao.cxx"
