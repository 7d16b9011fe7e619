poise_layer(ident DEPS poise_core poise_linalg poise_stage)
