find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(ZLIB REQUIRED)  # inflating compressed MAT elements for the structure check
poise_layer(io DEPS poise_core poise_stage poise_ident poise_lab poise_observer poise_validate poise_control poise_pipeline
            nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus PkgConfig::MATIO ZLIB::ZLIB)
