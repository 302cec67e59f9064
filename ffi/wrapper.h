/* The one header bindgen reads: the system's comedilib.h (Debian libcomedi-dev). */
#include <comedilib.h>
