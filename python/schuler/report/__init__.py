"""Text and HTML reports. Reports format what the library computes; they compute no navigation
math themselves."""
