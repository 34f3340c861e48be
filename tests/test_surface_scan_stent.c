/* test_surface_scan_stent.c: the surface-encoding checks of test_surface_util.h on the shared
 * scan stent at its README isovalues 156 and 656 (skips when the data is absent). */
#include "test_surface_util.h"

int main(void) { return tsu_scan_main("test_surface_scan_stent", 156, 656); }
