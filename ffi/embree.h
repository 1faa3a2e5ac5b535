/* The one header bindgen reads. build.rs defines SNELL_EMBREE4 when it found
 * Embree 4 (headers under embree4/), and nothing for Embree 3 (embree3/). */
#ifdef SNELL_EMBREE4
#include <embree4/rtcore.h>
#else
#include <embree3/rtcore.h>
#endif
