/* placeholder: the CLI lands with its own commit */
#include <stdio.h>
int main(void) { fputs("hoct: not built yet\n", stderr); return 1; }
