// stb_image for the window tests (window_fixture.h reads the screenshots with it).
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>
