# The lab: identification experiments on the virtual stage (the stage's simulator driven by
# ident's multisines), kept out of ident so that identification needs only core and linalg.
poise_layer(lab DEPS poise_core poise_stage poise_ident)
