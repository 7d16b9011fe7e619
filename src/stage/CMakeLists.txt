poise_layer(stage DEPS poise_core poise_linalg Boost::headers)
