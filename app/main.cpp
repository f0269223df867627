// sandslider: the command-line front end. Subcommands live in app/cmd_*.cpp.
#include <cstdio>
int main() { std::puts("sandslider " SANDSLIDER_VERSION); return 0; }
