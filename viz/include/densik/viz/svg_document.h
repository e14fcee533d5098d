// A small SVG document writer: the shapes the figures use, numbers written compactly, text
// escaped. Attributes other than geometry are passed through as written (`fill="#555"`).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace densik::viz {

struct Point {
  double x = 0.0;
  double y = 0.0;
};

/// Shortest decimal form of `value` with at most `decimals` digits after the point.
std::string Number(double value, int decimals = 4);

/// The colour of series `index` of a figure (eight, then again).
const std::string& SeriesColour(size_t index);

/// `text` with &, < and > escaped for SVG text and attribute values.
std::string Escape(std::string_view text);

class SvgDocument {
 public:
  /// A document of `width` x `height` pixels; `view_box` ("x y w h") maps user units onto them
  /// (empty: user units are pixels).
  SvgDocument(double width, double height, std::string_view view_box = "",
              std::string_view attributes = "");

  void Rect(double x, double y, double width, double height, std::string_view attributes = "");
  void Line(Point from, Point to, std::string_view attributes);
  void Circle(Point centre, double radius, std::string_view attributes,
              std::string_view tooltip = "");
  void Polyline(std::span<const Point> points, std::string_view attributes);
  void Text(Point at, std::string_view text, std::string_view attributes = "");
  void BeginGroup(std::string_view attributes);
  void EndGroup();

  /// The document, closed.
  std::string Finish() const;

 private:
  std::string body_;
};

}  // namespace densik::viz
