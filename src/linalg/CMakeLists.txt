poise_layer(linalg DEPS poise_core)
