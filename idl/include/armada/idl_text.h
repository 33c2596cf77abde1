#pragma once
/* The text of idl/armada.idl, verbatim (for recordings that carry their schema). */
#ifdef __cplusplus
extern "C" {
#endif
const char* armada_idl_text(void);
#ifdef __cplusplus
}
#endif
