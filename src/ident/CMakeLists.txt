poise_layer(ident DEPS poise_core poise_linalg TEST_DEPS poise_stage poise_lab)
