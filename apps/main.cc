#include "apps/explore.h"

int main(int argc, char** argv) { return roomex::app::Main(argc, argv); }
