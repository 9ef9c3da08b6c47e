/* What libdriftflow exports. The library is built with hidden visibility: only what the public
   headers declare (between DRIFTFLOW_API_BEGIN and DRIFTFLOW_API_END, or marked DRIFTFLOW_API)
   is reachable from an application or a plugin. A few internal headers, for the driftflow tool,
   its tests and its fuzz targets only, are exported between DRIFTFLOW_INTERNAL_BEGIN and
   DRIFTFLOW_INTERNAL_END: they are not part of the API and change without notice.

   Threading and lifetime: macros only. */
#ifndef DRIFTFLOW_EXPORT_H
#define DRIFTFLOW_EXPORT_H

#if defined(__GNUC__) || defined(__clang__)
#define DRIFTFLOW_API __attribute__((visibility("default")))
#define DRIFTFLOW_API_BEGIN _Pragma("GCC visibility push(default)")
#define DRIFTFLOW_API_END _Pragma("GCC visibility pop")
#else
#define DRIFTFLOW_API
#define DRIFTFLOW_API_BEGIN
#define DRIFTFLOW_API_END
#endif

/* The same export, named so that a reader sees the header is not public. */
#define DRIFTFLOW_INTERNAL_BEGIN DRIFTFLOW_API_BEGIN
#define DRIFTFLOW_INTERNAL_END DRIFTFLOW_API_END

#endif
