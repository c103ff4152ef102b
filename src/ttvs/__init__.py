"""ttvs: Chinese text to audiovisual speech.

Chinese text goes in; a talking face that speaks it in sync with synthesized Mandarin speech comes
out, with the MPEG-4 facial animation (FAP) stream behind it.
"""

__version__ = "0.1.0"
