// The one translation unit that compiles tinygltf's implementation. Image decoding comes from
// Debian's libstb (linked by capture/CMakeLists.txt), so stb's implementation is not defined
// here; writing glTF is never needed, which drops stb_image_write.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>
