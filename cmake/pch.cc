// The translation unit of etsdre_pch (cmake/EtsdrePch.cmake), which builds the precompiled header
// the library modules share; it has no code of its own.
