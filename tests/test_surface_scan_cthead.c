/* test_surface_scan_cthead.c: the surface-encoding checks of test_surface_util.h on the shared
 * scan cthead at its README isovalues 600 and 1500 (skips when the data is absent). */
#include "test_surface_util.h"

int main(void) { return tsu_scan_main("test_surface_scan_cthead", 600, 1500); }
