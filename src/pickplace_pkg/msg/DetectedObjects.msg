# Every object the perception node tracks, from one image.
Header header
DetectedObject[] objects
