/* optimizer - placeholder until its issue is implemented: it says so and fails, so
 * that nothing pretends to work. */
#include <stdio.h>

int main(void)
{
    fputs("optimizer: not yet implemented\n", stderr);
    return 2;
}
