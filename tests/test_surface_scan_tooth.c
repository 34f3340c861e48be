/* test_surface_scan_tooth.c: the surface-encoding checks of test_surface_util.h on the shared
 * scan tooth at its README isovalues 600 and 1000 (skips when the data is absent). */
#include "test_surface_util.h"

int main(void) { return tsu_scan_main("test_surface_scan_tooth", 600, 1000); }
