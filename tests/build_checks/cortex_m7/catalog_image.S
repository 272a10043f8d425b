/* The catalog image in flash: the V <= 5.0 catalog (README.md says how it was made). */
  .section .rodata.zenith_m7_catalog_image, "a"
  .global zenith_m7_catalog_image
  .global zenith_m7_catalog_image_end
zenith_m7_catalog_image:
  .incbin ZENITH_M7_CATALOG_FILE
zenith_m7_catalog_image_end:
